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
#include "core/tag_layout.h"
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

// Device kinds: an NDI tracker, the replay of a recording, an AprilTag camera.
enum class DeviceType { kNdi, kReplay, kCamera };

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
  // 3D RMS noise per marker, for the poses' covariance (ndi/marker_fit_covariance.h); the
  // model's quoted accuracy if unset (Vicra and Spectra 0.25 mm, Vega 0.12 mm).
  std::optional<double> marker_noise_rms_mm;
};

struct ReplayDeviceConfig {
  std::filesystem::path file;  // a PLUS sequence file (.igs.mha), absolute, exists
  bool realtime = true;        // play at the recorded pace, or as fast as possible
  bool loop = false;
};

// Where an AprilTag camera's frames come from (exactly one of the four is set).
enum class CameraSourceType { kV4l2, kVideo, kFolder, kIgtl };

// A camera on this machine, through OpenCV's V4L2 capture. 0: the camera's own setting.
struct CameraV4l2Source {
  std::string device = "/dev/video0";
  int width = 0;
  int height = 0;
  double fps = 0;
};

// A video file (absolute, exists), played at its own frame rate.
struct CameraVideoSource {
  std::filesystem::path file;
  bool loop = false;
};

// A folder of images (absolute, exists), taken in the order of their names at rate_hz.
struct CameraFolderSource {
  std::filesystem::path folder;
  double rate_hz = 10;
  bool loop = false;
};

// OpenIGTLink IMAGE messages from a sender (the virtual operating room) that this camera
// connects to; only messages whose DEVICE_NAME is device_name are taken.
struct CameraIgtlSource {
  std::string host = "127.0.0.1";
  int port = 18950;
  std::string device_name;  // the camera device's name unless given
};

struct CameraSourceConfig {
  CameraSourceType type = CameraSourceType::kV4l2;
  std::optional<CameraV4l2Source> v4l2;
  std::optional<CameraVideoSource> video;
  std::optional<CameraFolderSource> folder;
  std::optional<CameraIgtlSource> igtl;
};

// The apriltag library's options (server/devices/camera/tag_detector.h).
struct CameraDetectorConfig {
  std::string family = "tag36h11";
  double decimate = 2;
  double sigma = 0;
  bool refine_edges = true;
};

// Detection in regions around the tags' predicted positions, with a full-frame search every
// full_frame_every frames (and right after a body is lost) so new tags are found.
struct CameraRoiConfig {
  bool enabled = true;
  int full_frame_every = 10;
  int margin_px = 40;
  double search_decimation = 0;  // 0: full frames at the detector's decimation
};

struct CameraDeviceConfig {
  std::filesystem::path intrinsics;           // the calibration JSON (absolute, exists)
  std::string camera_frame;                   // a frame name: transforms are <Body>To<camera_frame>
  std::vector<std::filesystem::path> bodies;  // core/tag_layout.h files (absolute, exist)
  std::vector<TagLayout> layouts;             // the bodies' layouts, read and checked
  CameraSourceConfig source;
  double frame_rate_hz = 30;  // nominal rate: the validity window is two periods
  CameraDetectorConfig detector;
  double pixel_noise_px = 0.25;  // corner noise for the covariance (calibrated)
  CameraRoiConfig roi;
  // How long a pose stays valid after its exposure; two frame periods plus a detection
  // allowance if unset. A loaded machine that detects slowly needs more.
  std::optional<double> validity_s;
};

struct DeviceConfig {
  std::string name;
  DeviceType type = DeviceType::kNdi;
  std::optional<NdiDeviceConfig> ndi;        // set exactly when type is kNdi
  std::optional<ReplayDeviceConfig> replay;  // set exactly when type is kReplay
  std::optional<CameraDeviceConfig> camera;  // set exactly when type is kCamera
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

// One tool seen by several sources (the NDI tracker and AprilTag cameras), fused by covariance
// into one live transform (server/fusion.h). Each source is a live transform of a device; the
// static calibrations must connect its frames to the output's (for a camera's
// ReferenceTagsToCamA and the output ReferenceToTracker: ReferenceTagsToReference and
// CamAToTracker). The sources are then not live transforms of their own in the repository.
struct FusionSourceConfig {
  std::string device;                         // the name of a device in DeviceSetConfig::devices
  TransformName transform{"Body", "Camera"};  // one of its live transforms: "ReferenceTagsToCamA"
};

struct FusionConfig {
  TransformName output{"Tool", "Tracker"};  // "ReferenceToTracker"
  std::vector<FusionSourceConfig> sources;  // at least one; a (device, transform) once
  // After a source is lost or comes back, the output eases from where it was to the new set's
  // estimate with this time constant, so the switch does not jump; 0 switches at once.
  double handover_s = 1.0;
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
  std::vector<FusionConfig> fusion;  // fused outputs (server/fusion.h); may be empty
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
const char* ToString(CameraSourceType type);
const char* ToString(NdiModel model);
const char* ToString(NdiTransport transport);
const char* ToString(NdiReplyFormat format);
const char* ToString(IgtlHeaderVersion version);

}  // namespace ostnav
