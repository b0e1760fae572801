#pragma once
// The device set: everything ostnav-server needs to know about one setup, read from one JSON file
// (configs/README.md documents every field; configs/demo.json is the virtual operating room).
//
//   const DeviceSetConfig config = LoadDeviceSetConfig("configs/demo.json");
//
// Loading checks everything that can be checked without touching a device: types, ranges,
// unknown keys, unique names, that every tool names a device, that every referenced file exists,
// the form of the transform names to publish. A bad file throws ConfigError with the file, the
// field path and the reason. Paths in the file are relative to the file's folder; the struct holds
// them absolute. The full frame-graph check (can every published transform be computed?) is the
// server's, once it knows the calibrations' frames.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/logging.h"
#include "core/transform_name.h"
#include "core/usb_id.h"

namespace ostnav {

// OpenIGTLink header version the server speaks: kAuto answers each client in the version it uses.
enum class IgtlHeaderVersion { kAuto, kV1, kV2 };

struct ServerConfig {
  std::string bind_address = "127.0.0.1";  // an IPv4 or IPv6 address; "0.0.0.0" is every interface
  int port = 18944;                        // OpenIGTLink's usual port
  // Client addresses allowed to connect; loopback only by default.
  std::vector<std::string> allow = {"127.0.0.1", "::1"};
  // Control commands (calibration capture, registration, save) are refused without it.
  std::optional<std::string> control_secret;
  IgtlHeaderVersion header_version = IgtlHeaderVersion::kAuto;
};

// Device kinds. Cameras (AprilTag) come later: add kCamera and a CameraDeviceConfig next to these.
enum class DeviceType { kNdi, kReplay };

enum class NdiModel { kVicra, kSpectra, kVega };
enum class NdiTransport { kSerial, kTcp };
// NDI's reply formats for the tracking poll: binary BX or text TX.
enum class NdiReplyFormat { kBx, kTx };

struct NdiSerialConfig {
  std::string port = "auto";  // a tty path, or "auto": discover the USB serial adapter by usb_ids
  int baud = 921600;          // PLUS's recommendation for Polaris; the link starts at 9600
  bool hardware_handshake = true;                   // NDI recommends it at high rates
  std::vector<UsbId> usb_ids = {{0x0403, 0x6001}};  // FTDI FT232 (NDI's host USB converters)
};

struct NdiTcpConfig {
  std::string host;  // a Vega's address, or 127.0.0.1 for the simulator
  int port = 8765;   // NDI's network port
};

// Start the virtual operating room (ostnav-sim) in the server's place of the real tracker.
struct SimulationConfig {
  std::filesystem::path scenario;  // absolute; empty for the built-in default scenario
};

struct NdiDeviceConfig {
  NdiModel model = NdiModel::kVicra;
  NdiTransport transport = NdiTransport::kSerial;
  std::optional<NdiSerialConfig> serial;  // set exactly when transport is kSerial
  std::optional<NdiTcpConfig> tcp;        // set exactly when transport is kTcp
  NdiReplyFormat reply_format = NdiReplyFormat::kBx;
  std::optional<int> volume;  // 1-based measurement volume (VSEL); the device's default if unset
  std::optional<SimulationConfig> simulate;
};

struct ReplayDeviceConfig {
  std::filesystem::path file;  // a PLUS sequence file (.igs.mha), absolute, exists
  bool realtime = true;        // play at the recorded pace, or as fast as possible
  bool loop = false;
};

struct DeviceConfig {
  std::string name;
  DeviceType type = DeviceType::kNdi;
  std::optional<NdiDeviceConfig> ndi;        // set exactly when type is kNdi
  std::optional<ReplayDeviceConfig> replay;  // set exactly when type is kReplay
};

struct ToolConfig {
  std::string name;    // a frame name (core/transform_name.h): "Stylus" gives StylusToTracker
  std::string device;  // the name of a device in DeviceSetConfig::devices
  // Exactly one of the two marker descriptions (absolute paths, files exist).
  std::optional<std::filesystem::path> rom;       // NDI tool definition file (.rom)
  std::optional<std::filesystem::path> geometry;  // our JSON marker geometry
  // How long a pose stays valid after its measurement; the device's default if unset.
  std::optional<double> validity_s;
  // An NDI port handle (two hex digits, "0A") for wired tools; assigned by the device if unset.
  std::optional<std::string> port_handle;
};

struct RecordingConfig {
  std::filesystem::path folder;           // absolute; created by the recorder if missing
  std::vector<TransformName> transforms;  // what to record; the publish list if not given
  bool start = false;                     // start recording when the server starts
};

// The HMD compensation transform B2 (calibration/hmd_compensation.h), computed per frame from the
// HMD's and the patient reference's live poses and published as a transform of its own:
// ModelToVcs = inverse(VcsToHmd) * inverse(HmdToTracker) * PatientToTracker * ModelToPatient.
struct HmdCompensationConfig {
  // Every field is required in the file; the values here are only placeholders.
  std::string hmd_tool = "HMD";            // the tool on the HMD (HMDToTracker is live)
  std::string patient_tool = "Reference";  // the patient reference tool
  // R, VcsToHmd: ends in the HMD tool's frame.
  TransformName display_calibration{"Vcs", "HMD"};
  // ModelToPatient: ends in the patient tool's frame.
  TransformName model_registration{"Model", "Reference"};

  // The published B2: <model frame>To<VCS frame>, "ModelToVcs".
  TransformName Published() const {
    return TransformName(model_registration.from(), display_calibration.from());
  }
};

struct LogConfig {
  LogLevel level = LogLevel::kInfo;
  std::optional<std::filesystem::path> file;  // absolute; also log there (appending)
};

struct DeviceSetConfig {
  std::filesystem::path file;  // the file it was read from, absolute
  ServerConfig server;
  std::vector<DeviceConfig> devices;                // at least one
  std::vector<ToolConfig> tools;                    // may be empty
  std::vector<std::filesystem::path> calibrations;  // static transforms; absolute, exist
  std::vector<TransformName> publish;               // "StylusTipToReference", ...
  std::optional<RecordingConfig> recording;
  std::optional<HmdCompensationConfig> hmd;  // B2, published after the publish list
  std::optional<LogConfig> log;
  // Things that are allowed but probably not meant (also logged as warnings when loading).
  std::vector<std::string> warnings;

  const DeviceConfig* FindDevice(const std::string& name) const;
  const ToolConfig* FindTool(const std::string& name) const;
};

// Reads and checks a device-set file. Throws ConfigError (core/config_reader.h) on any problem.
DeviceSetConfig LoadDeviceSetConfig(const std::filesystem::path& file);
// The same for text in memory; `file` names it in messages and anchors relative paths.
DeviceSetConfig ParseDeviceSetConfig(const std::string& text, const std::filesystem::path& file);

const char* ToString(DeviceType type);
const char* ToString(NdiModel model);
const char* ToString(NdiTransport transport);
const char* ToString(NdiReplyFormat format);
const char* ToString(IgtlHeaderVersion version);

}  // namespace ostnav
