// ostnav-config: checks a device-set file the way ostnav-server will read it, without touching
// any device.
//
//   ostnav-config check configs/demo.json   summary and exit 0, or the error and exit 1
//   ostnav-config --help

#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "core/config_reader.h"
#include "core/device_set_config.h"
#include "core/logging.h"
#include "tools/cli/options.h"

namespace {

using namespace ostnav;

constexpr const char* kUsage = R"(usage: ostnav-config check FILE
       ostnav-config --help

Checks a device-set file (see configs/README.md) as ostnav-server reads it: JSON syntax, types,
ranges, unknown keys, unique names, tools naming existing devices, referenced files existing,
transform names. Touches no device.

  check FILE   print a summary and exit 0 if FILE is valid; print the error (file, field, reason)
               and exit 1 if it is not
  --help       print this help

Exit codes: 0 valid, 1 invalid config, 2 wrong command line.
)";

const char* LevelName(LogLevel level) {
  switch (level) {
    case LogLevel::kDebug:
      return "debug";
    case LogLevel::kInfo:
      return "info";
    case LogLevel::kWarning:
      return "warning";
    case LogLevel::kError:
      return "error";
    case LogLevel::kOff:
      return "off";
  }
  return "?";
}

std::string Join(const std::vector<std::string>& items) {
  std::string text;
  for (const std::string& item : items) text += (text.empty() ? "" : ", ") + item;
  return text.empty() ? "(none)" : text;
}

void PrintDevice(const DeviceConfig& device) {
  std::cout << "  " << device.name << ": " << ToString(device.type);
  if (device.ndi) {
    const NdiDeviceConfig& ndi = *device.ndi;
    std::cout << " " << ToString(ndi.model) << " over " << ToString(ndi.transport);
    if (ndi.serial) {
      std::cout << " " << ndi.serial->port << " at " << ndi.serial->baud << " baud, handshake "
                << (ndi.serial->hardware_handshake ? "on" : "off");
      if (ndi.serial->port == "auto") {
        std::vector<std::string> ids;
        for (const UsbId& id : ndi.serial->usb_ids) ids.push_back(ToString(id));
        std::cout << " (USB " << Join(ids) << ")";
      }
    }
    if (ndi.tcp) std::cout << " " << ndi.tcp->host << ":" << ndi.tcp->port;
    std::cout << ", replies " << ToString(ndi.reply_format);
    if (ndi.volume) std::cout << ", volume " << *ndi.volume;
    if (ndi.simulate) {
      std::cout << ", simulated ("
                << (ndi.simulate->scenario.empty() ? "default scenario"
                                                   : ndi.simulate->scenario.string())
                << ")";
    }
  }
  if (device.camera) {
    const CameraDeviceConfig& camera = *device.camera;
    const CameraSourceConfig& source = camera.source;
    std::cout << " " << camera.camera_frame << " from " << ToString(source.type);
    if (source.v4l2) {
      std::cout << " " << source.v4l2->device;
      if (source.v4l2->width > 0)
        std::cout << " " << source.v4l2->width << "x" << source.v4l2->height;
      if (source.v4l2->fps > 0) std::cout << " at " << source.v4l2->fps << " fps";
    }
    if (source.video)
      std::cout << " " << source.video->file.string() << (source.video->loop ? ", looping" : "");
    if (source.folder) {
      std::cout << " " << source.folder->folder.string() << " at " << source.folder->rate_hz
                << " Hz" << (source.folder->loop ? ", looping" : "");
    }
    if (source.igtl) {
      std::cout << " " << source.igtl->host << ":" << source.igtl->port << " (device "
                << source.igtl->device_name << ")";
    }
    std::cout << ", " << camera.frame_rate_hz << " Hz, " << camera.detector.family << " decimate "
              << camera.detector.decimate << ", ROI "
              << (camera.roi.enabled
                      ? "full frame every " + std::to_string(camera.roi.full_frame_every)
                      : std::string("off"))
              << "\n    intrinsics " << camera.intrinsics.string();
    for (std::size_t i = 0; i < camera.layouts.size(); ++i) {
      const TagLayout& layout = camera.layouts[i];
      std::vector<std::string> ids;
      for (const TagPlacement& tag : layout.tags) ids.push_back(std::to_string(tag.id));
      std::cout << "\n    body " << layout.body << " (" << layout.body << "To"
                << camera.camera_frame << "): tags " << Join(ids) << " from "
                << camera.bodies[i].string();
    }
  }
  if (device.replay) {
    std::cout << " " << device.replay->file.string()
              << (device.replay->realtime ? ", real time" : ", as fast as possible")
              << (device.replay->loop ? ", looping" : "");
  }
  std::cout << "\n";
}

void PrintSummary(const DeviceSetConfig& config) {
  const ServerConfig& server = config.server;
  std::cout << config.file.string() << ": valid\n"
            << "server: " << server.bind_address << ":" << server.port << ", allow "
            << Join(server.allow) << ", header version " << ToString(server.header_version)
            << ", control commands "
            << (server.control_secret ? "enabled (secret set)" : "disabled (no secret)") << "\n";
  std::cout << "devices (" << config.devices.size() << "):\n";
  for (const DeviceConfig& device : config.devices) PrintDevice(device);
  std::cout << "tools (" << config.tools.size() << "):\n";
  for (const ToolConfig& tool : config.tools) {
    std::cout << "  " << tool.name << " on " << tool.device << ": "
              << (tool.rom ? "rom " + tool.rom->string() : "geometry " + tool.geometry->string());
    if (tool.port_handle) std::cout << ", port handle " << *tool.port_handle;
    if (tool.validity_s) std::cout << ", valid for " << *tool.validity_s << " s";
    std::cout << "\n";
  }
  std::cout << "calibrations (" << config.calibrations.size() << "):\n";
  for (const auto& path : config.calibrations) std::cout << "  " << path.string() << "\n";
  std::vector<std::string> publish;
  for (const TransformName& name : config.publish) publish.push_back(name.ToString());
  std::cout << "publish: " << Join(publish) << "\n";
  if (config.recording) {
    std::vector<std::string> recorded;
    for (const TransformName& name : config.recording->transforms) {
      recorded.push_back(name.ToString());
    }
    std::cout << "recording: into " << config.recording->folder.string() << ": " << Join(recorded)
              << (config.recording->start ? ", starts with the server" : "") << "\n";
  }
  if (config.log) {
    std::cout << "log: level " << LevelName(config.log->level)
              << (config.log->file ? ", also to " + config.log->file->string() : "") << "\n";
  }
  for (const std::string& warning : config.warnings) std::cout << "warning: " << warning << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args;
  try {
    const ostnav::cli::ParsedOptions parsed =
        ostnav::cli::OptionSet()
            .Positionals("check FILE", 2, 2)
            .Parse(std::vector<std::string>(argv + 1, argv + argc));
    if (parsed.help()) {
      std::cout << kUsage;
      return 0;
    }
    args = parsed.positionals();
    if (args[0] != "check") throw ostnav::cli::UsageError("unknown command '" + args[0] + "'");
  } catch (const ostnav::cli::UsageError& e) {
    std::cerr << "ostnav-config: " << e.what() << "\n" << kUsage;
    return 2;
  }
  // The summary lists the warnings itself; the log would repeat them on stderr.
  SetLogLevel(LogLevel::kError);
  try {
    PrintSummary(LoadDeviceSetConfig(args[1]));
    return 0;
  } catch (const ConfigError& e) {
    std::cerr << "ostnav-config: " << e.what() << "\n";
    return 1;
  }
}
