#include "core/device_set_config.h"

#include <arpa/inet.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdio>
#include <map>

#include "core/config_reader.h"

namespace ostnav {
namespace {

namespace fs = std::filesystem;

bool IsIpAddress(const std::string& text) {
  unsigned char buffer[16];
  return inet_pton(AF_INET, text.c_str(), buffer) == 1 ||
         inet_pton(AF_INET6, text.c_str(), buffer) == 1;
}

bool IsLoopback(const std::string& address) {
  unsigned char ipv4[4];
  if (inet_pton(AF_INET, address.c_str(), ipv4) == 1) return ipv4[0] == 127;  // 127.0.0.0/8
  return address == "::1";
}

bool IsWildcard(const std::string& address) {
  return address == "0.0.0.0" || address == "::";
}

std::string Quote(const std::string& text) {
  return "\"" + text + "\"";
}

ConfigCheck<std::string> IsAddress() {
  return [](const std::string& value) -> std::string {
    if (IsIpAddress(value)) return "";
    return Quote(value) + " is not an IP address: expected an IPv4 or IPv6 address like 127.0.0.1";
  };
}

ConfigCheck<std::string> IsHost() {
  return [](const std::string& value) -> std::string {
    if (value.empty()) return "must not be empty";
    if (std::any_of(value.begin(), value.end(),
                    [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; })) {
      return Quote(value) + " is not a host name or address: it contains white space";
    }
    return "";
  };
}

// A tool's name is a frame name, and <name>ToTracker must read back unambiguously.
ConfigCheck<std::string> IsToolFrameName() {
  return [](const std::string& value) -> std::string {
    try {
      static_cast<void>(TransformName(value, "Tracker"));  // throws if not usable
      return "";
    } catch (const TransformNameError& e) {
      return Quote(value) + " is not a usable frame name: " + e.what();
    }
  };
}

// A path that must name an existing regular file.
fs::path ExistingFile(const ConfigNode& node) {
  const fs::path path = node.ResolvePath(node.As<std::string>());
  std::error_code error;
  if (!fs::exists(path, error)) node.Fail("the file " + path.string() + " does not exist");
  if (!fs::is_regular_file(path, error)) node.Fail(path.string() + " is not a regular file");
  return path;
}

fs::path RequiredExistingFile(const ConfigNode& node, std::string_view key) {
  return ExistingFile(node.Child(key));
}

// "vvvv:pppp", four hex digits each.
UsbId ReadUsbId(const ConfigNode& node) {
  const std::string text = node.As<std::string>();
  const std::optional<UsbId> id = ParseUsbId(text);
  if (!id) {
    node.Fail(Quote(text) + " is not a USB id: expected \"vvvv:pppp\" in hex, like \"0403:6001\"");
  }
  return *id;
}

// A list of transform names, each of the form <From>To<To>, no duplicates.
std::vector<TransformName> ReadTransformNames(const ConfigNode& list) {
  std::vector<TransformName> names;
  std::map<std::string, std::string> where;  // name -> path of its first mention
  for (const ConfigNode& element : list.As<std::vector<ConfigNode>>()) {
    const std::string text = element.As<std::string>();
    std::optional<TransformName> name;
    try {
      name = TransformName::Parse(text);
    } catch (const TransformNameError& e) {
      element.Fail(std::string(e.what()) + " (a transform name is like StylusTipToReference)");
    }
    if (name->from() == name->to()) {
      element.Fail(Quote(text) + " maps the frame " + name->from() + " to itself");
    }
    const auto [it, inserted] = where.emplace(text, element.path());
    if (!inserted) element.Fail(Quote(text) + " is listed twice (also at " + it->second + ")");
    names.push_back(*name);
  }
  return names;
}

ServerConfig ReadServer(const ConfigNode& node) {
  ServerConfig server;
  server.bind_address =
      node.Optional<std::string>("bind_address", server.bind_address, IsAddress());
  server.port = node.Optional<int>("port", server.port, InRange(1, 65535));
  if (node.Has("allow")) {
    const ConfigNode allow = node.Child("allow");
    server.allow.clear();
    for (const ConfigNode& element : allow.As<std::vector<ConfigNode>>()) {
      server.allow.push_back(element.As<std::string>());
      const std::string problem = IsAddress()(server.allow.back());
      if (!problem.empty()) element.Fail(problem);
    }
    if (server.allow.empty()) {
      allow.Fail("no client could connect: list at least one address (127.0.0.1 for this machine)");
    }
  }
  server.control_secret = node.Find<std::string>("control_secret", NotEmpty());
  const std::string header =
      node.Optional<std::string>("header_version", "auto", OneOf({"auto", "1", "2"}));
  server.header_version = header == "1"   ? IgtlHeaderVersion::kV1
                          : header == "2" ? IgtlHeaderVersion::kV2
                                          : IgtlHeaderVersion::kAuto;
  node.RejectUnknownKeys();
  return server;
}

NdiSerialConfig ReadSerial(const ConfigNode& node) {
  NdiSerialConfig serial;
  serial.port = node.Optional<std::string>("port", serial.port, NotEmpty());
  if (serial.port != "auto" && serial.port.front() != '/') {
    node.FailAt("port", Quote(serial.port) +
                            " is not a serial device: expected a path like /dev/ttyUSB0, or "
                            "\"auto\" to find the USB adapter");
  }
  serial.baud = node.Optional<int>(
      "baud", serial.baud, OneOf({9600, 14400, 19200, 38400, 57600, 115200, 921600, 1228739}));
  serial.hardware_handshake = node.Optional<bool>("hardware_handshake", serial.hardware_handshake);
  if (node.Has("usb_ids")) {
    const ConfigNode list = node.Child("usb_ids");
    serial.usb_ids.clear();
    for (const ConfigNode& element : list.As<std::vector<ConfigNode>>()) {
      serial.usb_ids.push_back(ReadUsbId(element));
    }
    if (serial.usb_ids.empty() && serial.port == "auto") {
      list.Fail("port \"auto\" needs at least one USB id to look for");
    }
  }
  node.RejectUnknownKeys();
  return serial;
}

NdiTcpConfig ReadTcp(const ConfigNode& node) {
  NdiTcpConfig tcp;
  tcp.host = node.Required<std::string>("host", IsHost());
  tcp.port = node.Optional<int>("port", tcp.port, InRange(1, 65535));
  node.RejectUnknownKeys();
  return tcp;
}

NdiDeviceConfig ReadNdi(const ConfigNode& node) {
  NdiDeviceConfig ndi;
  const std::string model =
      node.Required<std::string>("model", OneOf({"vicra", "spectra", "vega"}));
  ndi.model = model == "vicra"     ? NdiModel::kVicra
              : model == "spectra" ? NdiModel::kSpectra
                                   : NdiModel::kVega;
  const std::string transport = node.Required<std::string>("transport", OneOf({"serial", "tcp"}));
  // The other transport's settings would be ignored, which is never what was meant.
  const std::string other = transport == "serial" ? "tcp" : "serial";
  if (node.Has(other)) {
    node.FailAt(other, "given, but transport is " + Quote(transport));
  }
  if (transport == "serial") {
    ndi.transport = NdiTransport::kSerial;
    ndi.serial =
        node.Has("serial") ? ReadSerial(node.Required<ConfigNode>("serial")) : NdiSerialConfig{};
  } else {
    ndi.transport = NdiTransport::kTcp;
    ndi.tcp = ReadTcp(node.Required<ConfigNode>("tcp"));
  }
  const std::string reply_format =
      node.Optional<std::string>("reply_format", "BX", OneOf({"BX", "TX"}));
  ndi.reply_format = reply_format == "TX" ? NdiReplyFormat::kTx : NdiReplyFormat::kBx;
  ndi.volume = node.Find<int>("volume", AtLeast(1));
  ndi.marker_noise_rms_mm = node.Find<double>("marker_noise_rms_mm", Positive());

  if (node.Has("simulate")) {
    const ConfigNode simulate = node.Child("simulate");
    const std::string scenario = simulate.As<std::string>();
    ndi.simulate = SimulationConfig{};
    if (scenario != "default") ndi.simulate->scenario = ExistingFile(simulate);
    // The simulator runs on this machine: the driver must reach it here.
    if (ndi.tcp && !IsLoopback(ndi.tcp->host) && ndi.tcp->host != "localhost") {
      node.Child("tcp").FailAt("host", Quote(ndi.tcp->host) +
                                           " is not this machine, but simulate starts the "
                                           "simulator here: use 127.0.0.1");
    }
    if (ndi.serial && ndi.serial->port != "auto") {
      node.Child("serial").FailAt(
          "port", "simulate creates its own pseudo-terminal: leave the port out (or \"auto\")");
    }
  }
  return ndi;
}

ReplayDeviceConfig ReadReplay(const ConfigNode& node) {
  ReplayDeviceConfig replay;
  replay.file = RequiredExistingFile(node, "file");
  replay.realtime = node.Optional<bool>("realtime", replay.realtime);
  replay.loop = node.Optional<bool>("loop", replay.loop);
  return replay;
}

fs::path ExistingFolder(const ConfigNode& node) {
  const fs::path path = node.ResolvePath(node.As<std::string>());
  std::error_code error;
  if (!fs::exists(path, error)) node.Fail("the folder " + path.string() + " does not exist");
  if (!fs::is_directory(path, error)) node.Fail(path.string() + " is not a folder");
  return path;
}

CameraSourceConfig ReadCameraSource(const ConfigNode& node) {
  CameraSourceConfig source;
  const std::string type =
      node.Required<std::string>("type", OneOf({"v4l2", "video", "folder", "igtl"}));
  if (type == "v4l2") {
    source.type = CameraSourceType::kV4l2;
    CameraV4l2Source v4l2;
    v4l2.device = node.Optional<std::string>("device", v4l2.device, NotEmpty());
    if (v4l2.device.front() != '/') {
      node.FailAt("device",
                  Quote(v4l2.device) + " is not a video device: expected a path like /dev/video0");
    }
    v4l2.width = node.Optional<int>("width", 0, InRange(1, 16384));
    v4l2.height = node.Optional<int>("height", 0, InRange(1, 16384));
    if ((v4l2.width == 0) != (v4l2.height == 0)) {
      node.Fail("give both \"width\" and \"height\", or neither (the camera's own size)");
    }
    v4l2.fps = node.Optional<double>("fps", 0, InRange(0.1, 1000.0));
    source.v4l2 = v4l2;
  } else if (type == "video") {
    source.type = CameraSourceType::kVideo;
    CameraVideoSource video;
    video.file = RequiredExistingFile(node, "file");
    video.loop = node.Optional<bool>("loop", video.loop);
    source.video = video;
  } else if (type == "folder") {
    source.type = CameraSourceType::kFolder;
    CameraFolderSource folder;
    folder.folder = ExistingFolder(node.Child("folder"));
    folder.rate_hz = node.Optional<double>("rate_hz", folder.rate_hz, InRange(0.1, 1000.0));
    folder.loop = node.Optional<bool>("loop", folder.loop);
    source.folder = folder;
  } else {
    source.type = CameraSourceType::kIgtl;
    CameraIgtlSource igtl;
    igtl.host = node.Optional<std::string>("host", igtl.host, IsHost());
    igtl.port = node.Optional<int>("port", igtl.port, InRange(1, 65535));
    igtl.device_name =
        node.Optional<std::string>("device_name", "", [](const std::string& value) -> std::string {
          if (value.empty()) return "must not be empty";
          if (value.size() > 20) return Quote(value) + " is longer than OpenIGTLink's 20 bytes";
          return "";
        });
    source.igtl = igtl;
  }
  node.RejectUnknownKeys();
  return source;
}

CameraDetectorConfig ReadCameraDetector(const ConfigNode& node) {
  CameraDetectorConfig detector;
  detector.family = node.Optional<std::string>(
      "family", detector.family, OneOf({"tag36h11", "tag25h9", "tag16h5", "tagStandard41h12"}));
  detector.decimate = node.Optional<double>("decimate", detector.decimate, InRange(1.0, 8.0));
  detector.sigma = node.Optional<double>("sigma", detector.sigma, InRange(0.0, 10.0));
  detector.refine_edges = node.Optional<bool>("refine_edges", detector.refine_edges);
  node.RejectUnknownKeys();
  return detector;
}

CameraRoiConfig ReadCameraRoi(const ConfigNode& node) {
  CameraRoiConfig roi;
  roi.enabled = node.Optional<bool>("enabled", roi.enabled);
  roi.full_frame_every =
      node.Optional<int>("full_frame_every", roi.full_frame_every, InRange(1, 1000));
  roi.margin_px = node.Optional<int>("margin_px", roi.margin_px, InRange(0, 1000));
  roi.search_decimation =
      node.Optional<double>("search_decimation", roi.search_decimation, InRange(0.0, 8.0));
  node.RejectUnknownKeys();
  return roi;
}

// The source's own frame rate, when the config says it.
std::optional<double> SourceRateHz(const CameraSourceConfig& source) {
  if (source.v4l2 && source.v4l2->fps > 0) return source.v4l2->fps;
  if (source.folder) return source.folder->rate_hz;
  return std::nullopt;
}

CameraDeviceConfig ReadCamera(const ConfigNode& node, const std::string& device_name,
                              std::vector<std::string>& warnings) {
  CameraDeviceConfig camera;
  camera.intrinsics = RequiredExistingFile(node, "intrinsics");
  camera.camera_frame = node.Required<std::string>("camera_frame", IsToolFrameName());
  camera.detector =
      node.Has("detector") ? ReadCameraDetector(node.Child("detector")) : CameraDetectorConfig{};
  camera.source = ReadCameraSource(node.Child("source"));
  if (camera.source.igtl && camera.source.igtl->device_name.empty()) {
    if (device_name.size() > 20) {
      node.Child("source").Fail("the device name " + Quote(device_name) +
                                " is longer than OpenIGTLink's 20 bytes: give \"device_name\"");
    }
    camera.source.igtl->device_name = device_name;
  }

  const ConfigNode bodies = node.Child("bodies");
  std::map<std::string, std::string> body_paths;  // body name -> where it was given
  std::map<int, std::string> tag_bodies;          // tag id -> the body carrying it
  for (const ConfigNode& element : bodies.As<std::vector<ConfigNode>>()) {
    const fs::path path = ExistingFile(element);
    TagLayout layout = LoadTagLayout(path);  // its own errors name the layout file
    const std::string problem = IsToolFrameName()(layout.body);
    if (!problem.empty()) element.Fail(path.string() + ": body: " + problem);
    if (layout.body == camera.camera_frame) {
      element.Fail(path.string() + ": the body " + Quote(layout.body) +
                   " has the camera's frame name");
    }
    if (layout.family != camera.detector.family) {
      element.Fail(path.string() + ": the body's tags are " + layout.family +
                   " but the detector looks for " + camera.detector.family +
                   " (camera.detector.family)");
    }
    const auto [it, inserted] = body_paths.emplace(layout.body, element.path());
    if (!inserted) {
      element.Fail(path.string() + ": the body " + Quote(layout.body) + " is already given by " +
                   it->second);
    }
    for (const TagPlacement& tag : layout.tags) {
      const auto [other, fresh] = tag_bodies.emplace(tag.id, layout.body);
      if (!fresh) {
        element.Fail(path.string() + ": tag " + std::to_string(tag.id) + " is also on the body " +
                     Quote(other->second) +
                     ": a camera must tell its bodies apart by their tag ids");
      }
    }
    camera.bodies.push_back(path);
    camera.layouts.push_back(std::move(layout));
  }
  if (camera.bodies.empty()) bodies.Fail("a camera needs at least one body (a tag layout file)");

  const std::optional<double> source_rate = SourceRateHz(camera.source);
  camera.frame_rate_hz = node.Optional<double>(
      "frame_rate_hz", source_rate.value_or(camera.frame_rate_hz), InRange(0.1, 1000.0));
  if (source_rate && *source_rate < camera.frame_rate_hz) {
    warnings.push_back("device " + Quote(device_name) + ": frame_rate_hz " +
                       std::to_string(camera.frame_rate_hz) + " is above the source's " +
                       std::to_string(*source_rate) + " Hz: poses will go MISSING between frames");
  }
  camera.pixel_noise_px =
      node.Optional<double>("pixel_noise_px", camera.pixel_noise_px, InRange(0.001, 10.0));
  camera.roi = node.Has("roi") ? ReadCameraRoi(node.Child("roi")) : CameraRoiConfig{};
  if (node.Has("validity_s"))
    camera.validity_s = node.Required<double>("validity_s", InRange(0.001, 10.0));
  node.RejectUnknownKeys();
  return camera;
}

DeviceConfig ReadDevice(const ConfigNode& node, std::vector<std::string>& warnings) {
  DeviceConfig device;
  device.name = node.Required<std::string>("name", NotEmpty());
  const std::string type = node.Required<std::string>("type", OneOf({"ndi", "replay", "camera"}));
  if (type == "ndi") {
    device.type = DeviceType::kNdi;
    device.ndi = ReadNdi(node);
  } else if (type == "replay") {
    device.type = DeviceType::kReplay;
    device.replay = ReadReplay(node);
  } else {
    device.type = DeviceType::kCamera;
    device.camera = ReadCamera(node.Required<ConfigNode>("camera"), device.name, warnings);
  }
  node.RejectUnknownKeys();
  return device;
}

ToolConfig ReadTool(const ConfigNode& node, const std::vector<DeviceConfig>& devices) {
  ToolConfig tool;
  tool.name = node.Required<std::string>("name", IsToolFrameName());
  if (tool.name == "Tracker") {
    node.FailAt("name", "\"Tracker\" is the tracker's own frame: give the tool another name");
  }
  tool.device = node.Required<std::string>("device");
  const auto device = std::find_if(devices.begin(), devices.end(),
                                   [&](const DeviceConfig& d) { return d.name == tool.device; });
  if (device == devices.end()) {
    std::string known;
    for (const DeviceConfig& d : devices) known += (known.empty() ? "" : ", ") + Quote(d.name);
    node.FailAt("device", "no device is named " + Quote(tool.device) + " (devices: " + known + ")");
  }

  const bool has_rom = node.Has("rom");
  const bool has_geometry = node.Has("geometry");
  if (has_rom && has_geometry) {
    node.Fail("has both \"rom\" and \"geometry\": give exactly one marker description");
  }
  if (!has_rom && !has_geometry) {
    node.Fail(
        "needs a marker description: \"rom\" (an NDI .rom file) or \"geometry\" (a JSON "
        "marker geometry)");
  }
  if (has_rom) tool.rom = RequiredExistingFile(node, "rom");
  if (has_geometry) tool.geometry = RequiredExistingFile(node, "geometry");

  tool.validity_s = node.Find<double>("validity_s", Positive());
  tool.port_handle = node.Find<std::string>("port_handle", [](const std::string& value) {
    const bool hex2 = value.size() == 2 && std::isxdigit(static_cast<unsigned char>(value[0])) &&
                      std::isxdigit(static_cast<unsigned char>(value[1]));
    return hex2 ? std::string()
                : Quote(value) + " is not a port handle: expected two hex digits, like \"0A\"";
  });
  if (device->type == DeviceType::kCamera) {
    node.FailAt("device", "device " + Quote(tool.device) +
                              " is a camera: a camera's bodies come from its tag layouts "
                              "(camera.bodies), not from tools");
  }
  if (tool.port_handle && device->type != DeviceType::kNdi) {
    node.FailAt("port_handle",
                "port handles are NDI's; device " + Quote(tool.device) + " is not an NDI tracker");
  }
  node.RejectUnknownKeys();
  return tool;
}

RecordingConfig ReadRecording(const ConfigNode& node, const std::vector<TransformName>& publish) {
  RecordingConfig recording;
  recording.folder = node.ResolvePath(node.Required<std::string>("folder", NotEmpty()));
  std::error_code error;
  if (fs::exists(recording.folder, error) && !fs::is_directory(recording.folder, error)) {
    node.FailAt("folder", recording.folder.string() + " exists and is not a folder");
  }
  recording.transforms =
      node.Has("transforms") ? ReadTransformNames(node.Child("transforms")) : publish;
  recording.start = node.Optional<bool>("start", recording.start);
  node.RejectUnknownKeys();
  return recording;
}

// One transform name, of the form <From>To<To> with two different frames.
TransformName ReadTransformName(const ConfigNode& node) {
  const std::string text = node.As<std::string>();
  std::optional<TransformName> name;
  try {
    name = TransformName::Parse(text);
  } catch (const TransformNameError& e) {
    node.Fail(std::string(e.what()) + " (a transform name is like VcsToHMD)");
  }
  if (name->from() == name->to()) {
    node.Fail(Quote(text) + " maps the frame " + name->from() + " to itself");
  }
  return *name;
}

HmdCompensationConfig ReadHmd(const ConfigNode& node, const DeviceSetConfig& config) {
  HmdCompensationConfig hmd;
  auto read_tool = [&](std::string_view key) {
    const std::string name = node.Required<std::string>(key, NotEmpty());
    if (config.FindTool(name) == nullptr) {
      std::string known;
      for (const ToolConfig& tool : config.tools) {
        known += known.empty() ? "" : ", ";
        known += Quote(tool.name);
      }
      node.FailAt(key, "no tool is named " + Quote(name) +
                           " (tools: " + (known.empty() ? std::string("none") : known) + ")");
    }
    return name;
  };
  hmd.hmd_tool = read_tool("hmd_tool");
  hmd.patient_tool = read_tool("patient_tool");
  if (hmd.hmd_tool == hmd.patient_tool) {
    node.FailAt("patient_tool", "is the HMD tool too: B2 needs two different tools");
  }
  hmd.display_calibration = ReadTransformName(node.Child("display_calibration"));
  if (hmd.display_calibration.to() != hmd.hmd_tool) {
    node.FailAt("display_calibration", Quote(hmd.display_calibration.ToString()) +
                                           " must end in the HMD tool's frame: expected <Vcs>To" +
                                           hmd.hmd_tool);
  }
  hmd.model_registration = ReadTransformName(node.Child("model_registration"));
  if (hmd.model_registration.to() != hmd.patient_tool) {
    node.FailAt("model_registration",
                Quote(hmd.model_registration.ToString()) +
                    " must end in the patient tool's frame: expected <Model>To" + hmd.patient_tool);
  }
  if (hmd.model_registration.from() == hmd.display_calibration.from()) {
    node.FailAt("model_registration", "the model frame and the VCS frame must differ");
  }
  const std::string published = hmd.Published().ToString();
  for (const TransformName& name : config.publish) {
    if (name.ToString() == published || name.Inverse().ToString() == published) {
      node.Fail("publishes " + Quote(published) + " itself (B2); remove it from \"publish\"");
    }
  }
  node.RejectUnknownKeys();
  return hmd;
}

// One fused output and its sources; `config` has its devices already.
FusionConfig ReadFusion(const ConfigNode& node, const DeviceSetConfig& config) {
  FusionConfig fusion;
  fusion.output = ReadTransformName(node.Child("output"));
  const ConfigNode sources = node.Child("sources");
  std::map<std::string, std::string> source_paths;
  for (const ConfigNode& element : sources.As<std::vector<ConfigNode>>()) {
    FusionSourceConfig source;
    source.device = element.Required<std::string>("device", NotEmpty());
    if (config.FindDevice(source.device) == nullptr) {
      std::string known;
      for (const DeviceConfig& d : config.devices) {
        known += known.empty() ? "" : ", ";
        known += Quote(d.name);
      }
      element.FailAt("device",
                     "no device is named " + Quote(source.device) + " (devices: " + known + ")");
    }
    source.transform = ReadTransformName(element.Child("transform"));
    element.RejectUnknownKeys();
    std::string key = source.device;
    key += '/';
    key += source.transform.ToString();
    const auto [it, inserted] = source_paths.emplace(key, element.path());
    if (!inserted) {
      element.Fail("the source " + Quote(source.transform.ToString()) + " of device " +
                   Quote(source.device) + " is already listed at " + it->second);
    }
    fusion.sources.push_back(std::move(source));
  }
  if (fusion.sources.empty()) sources.Fail("a fused output needs at least one source");
  fusion.handover_s = node.Optional<double>("handover_s", fusion.handover_s, InRange(0.0, 60.0));
  node.RejectUnknownKeys();
  return fusion;
}

LogConfig ReadLog(const ConfigNode& node) {
  LogConfig log;
  log.level = LogLevelFromString(
      node.Optional<std::string>("level", "info", OneOf({"debug", "info", "warning", "error"})));
  if (node.Has("file")) {
    log.file = node.ResolvePath(node.Required<std::string>("file", NotEmpty()));
  }
  node.RejectUnknownKeys();
  return log;
}

DeviceSetConfig ReadDeviceSet(const ConfigNode& root) {
  DeviceSetConfig config;
  config.file = fs::absolute(root.file()).lexically_normal();

  if (root.Has("server")) config.server = ReadServer(root.Required<ConfigNode>("server"));

  const ConfigNode devices = root.Child("devices");
  std::map<std::string, std::string> device_paths;
  for (const ConfigNode& element : devices.As<std::vector<ConfigNode>>()) {
    config.devices.push_back(ReadDevice(element, config.warnings));
    const auto [it, inserted] = device_paths.emplace(config.devices.back().name, element.path());
    if (!inserted) {
      element.FailAt("name",
                     "the device name " + Quote(it->first) + " is already used by " + it->second);
    }
  }
  if (config.devices.empty()) devices.Fail("the device set needs at least one device");
  // Two cameras with one frame name would feed the same <Body>To<Camera> transforms.
  std::map<std::string, std::string> camera_frames;  // frame -> device name
  for (std::size_t i = 0; i < config.devices.size(); ++i) {
    const DeviceConfig& device = config.devices[i];
    if (!device.camera) continue;
    const auto [it, inserted] = camera_frames.emplace(device.camera->camera_frame, device.name);
    if (!inserted) {
      devices.As<std::vector<ConfigNode>>()[i].Child("camera").FailAt(
          "camera_frame", "the frame " + Quote(it->first) + " is already the camera " +
                              Quote(it->second) + "'s: give each camera its own frame");
    }
  }

  if (root.Has("tools")) {
    std::map<std::string, std::string> tool_paths;
    for (const ConfigNode& element : root.Child("tools").As<std::vector<ConfigNode>>()) {
      config.tools.push_back(ReadTool(element, config.devices));
      const auto [it, inserted] = tool_paths.emplace(config.tools.back().name, element.path());
      const ToolConfig* first = config.FindTool(config.tools.back().name);
      if (!inserted && first->device != config.tools.back().device) {
        // One tool seen by two sources is what the "fusion" section (server/fusion.h) is for.
        element.FailAt("device", "the tool " + Quote(it->first) + " is already fed by device " +
                                     Quote(first->device) + " (" + it->second +
                                     "): a tool belongs to one device; to track it with several, "
                                     "list their transforms as the sources of one output in "
                                     "\"fusion\"");
      }
      if (!inserted) {
        element.FailAt("name",
                       "the tool name " + Quote(it->first) + " is already used by " + it->second);
      }
    }
  }

  if (root.Has("calibrations")) {
    for (const ConfigNode& element : root.Child("calibrations").As<std::vector<ConfigNode>>()) {
      const fs::path path = ExistingFile(element);
      if (std::find(config.calibrations.begin(), config.calibrations.end(), path) !=
          config.calibrations.end()) {
        element.Fail(path.string() + " is listed twice");
      }
      config.calibrations.push_back(path);
    }
  }

  if (root.Has("publish")) config.publish = ReadTransformNames(root.Child("publish"));
  if (root.Has("recording")) {
    config.recording = ReadRecording(root.Required<ConfigNode>("recording"), config.publish);
  }
  if (root.Has("hmd")) config.hmd = ReadHmd(root.Required<ConfigNode>("hmd"), config);
  if (root.Has("log")) config.log = ReadLog(root.Required<ConfigNode>("log"));
  if (root.Has("fusion")) {
    // Each output once, and each (device, transform) the source of one output only.
    std::map<std::string, std::string> output_paths;
    std::map<std::string, std::string> source_paths;
    for (const ConfigNode& element : root.Child("fusion").As<std::vector<ConfigNode>>()) {
      FusionConfig fusion = ReadFusion(element, config);
      for (const std::string& name :
           {fusion.output.ToString(), fusion.output.Inverse().ToString()}) {
        const auto it = output_paths.find(name);
        if (it != output_paths.end()) {
          element.FailAt("output",
                         Quote(fusion.output.ToString()) + " is already fused at " + it->second);
        }
      }
      output_paths.emplace(fusion.output.ToString(), element.path());
      for (std::size_t i = 0; i < fusion.sources.size(); ++i) {
        std::string key = fusion.sources[i].device;
        key += '/';
        key += fusion.sources[i].transform.ToString();
        const auto [it, inserted] = source_paths.emplace(key, element.path());
        if (!inserted) {
          element.Fail("sources[" + std::to_string(i) + "]: the source " +
                       Quote(fusion.sources[i].transform.ToString()) + " of device " +
                       Quote(fusion.sources[i].device) + " already feeds the output at " +
                       it->second);
        }
      }
      config.fusion.push_back(std::move(fusion));
    }
  }
  root.RejectUnknownKeys();

  // Allowed, but worth a second look.
  if (IsWildcard(config.server.bind_address)) {
    const bool loopback_only = std::all_of(config.server.allow.begin(), config.server.allow.end(),
                                           [](const std::string& a) { return IsLoopback(a); });
    config.warnings.push_back("server.bind_address " + Quote(config.server.bind_address) +
                              " listens on every network interface" +
                              (loopback_only ? ", but server.allow admits this machine only"
                                             : "; only the addresses in server.allow may connect"));
  }
  for (const std::string& warning : config.warnings) {
    OSTNAV_LOG_WARNING(root.file() << ": " << warning);
  }
  return config;
}

}  // namespace

const DeviceConfig* DeviceSetConfig::FindDevice(const std::string& name) const {
  for (const DeviceConfig& device : devices) {
    if (device.name == name) return &device;
  }
  return nullptr;
}

const ToolConfig* DeviceSetConfig::FindTool(const std::string& name) const {
  for (const ToolConfig& tool : tools) {
    if (tool.name == name) return &tool;
  }
  return nullptr;
}

DeviceSetConfig LoadDeviceSetConfig(const fs::path& file) {
  return ReadDeviceSet(LoadConfigFile(file));
}

DeviceSetConfig ParseDeviceSetConfig(const std::string& text, const fs::path& file) {
  return ReadDeviceSet(ParseConfigText(text, file));
}

const char* ToString(DeviceType type) {
  switch (type) {
    case DeviceType::kNdi:
      return "ndi";
    case DeviceType::kReplay:
      return "replay";
    case DeviceType::kCamera:
      return "camera";
  }
  return "?";
}

const char* ToString(CameraSourceType type) {
  switch (type) {
    case CameraSourceType::kV4l2:
      return "v4l2";
    case CameraSourceType::kVideo:
      return "video";
    case CameraSourceType::kFolder:
      return "folder";
    case CameraSourceType::kIgtl:
      return "igtl";
  }
  return "?";
}

const char* ToString(NdiModel model) {
  switch (model) {
    case NdiModel::kVicra:
      return "vicra";
    case NdiModel::kSpectra:
      return "spectra";
    case NdiModel::kVega:
      return "vega";
  }
  return "?";
}

const char* ToString(NdiTransport transport) {
  return transport == NdiTransport::kSerial ? "serial" : "tcp";
}

const char* ToString(NdiReplyFormat format) {
  return format == NdiReplyFormat::kBx ? "BX" : "TX";
}

const char* ToString(IgtlHeaderVersion version) {
  switch (version) {
    case IgtlHeaderVersion::kAuto:
      return "auto";
    case IgtlHeaderVersion::kV1:
      return "1";
    case IgtlHeaderVersion::kV2:
      return "2";
  }
  return "?";
}

}  // namespace ostnav
