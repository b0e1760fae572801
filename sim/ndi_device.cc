#include "sim/ndi_device.h"

#include "ndi/bx_reply.h"
#include "ndi/command.h"
#include "ndi/crc16.h"
#include "ndi/device_error.h"
#include "ndi/port_handle_replies.h"
#include "ndi/reply.h"
#include "ndi/rom_file.h"
#include "ndi/tracking_reply.h"
#include "ndi/tx_reply.h"
#include "ndi/version_replies.h"
#include "sim/marker_measurement.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <random>
#include <set>

namespace ostnav::sim {

using ndi::DeviceError;

namespace {

std::string Error(DeviceError error) {
  return ndi::FormatErrorReply(error);
}
std::string Okay() {
  return ndi::FormatAsciiReply("OKAY");
}

// Parses exactly `digits` hex digits; nullopt for anything else.
std::optional<unsigned> Hex(std::string_view text, std::size_t digits) {
  if (text.size() != digits || digits == 0) return std::nullopt;
  unsigned value = 0;
  for (const char c : text) {
    if (!std::isxdigit(static_cast<unsigned char>(c))) return std::nullopt;
    value = value * 16 + static_cast<unsigned>(std::isdigit(static_cast<unsigned char>(c))
                                                   ? c - '0'
                                                   : std::toupper(c) - 'A' + 10);
  }
  return value;
}

bool IsSetupOnly(const std::string& name) {
  static const std::set<std::string> kSetupOnly = {"PHRQ", "PVWR",   "PINIT",  "PENA",
                                                   "PDIS", "PHF",    "PHSR",   "PHINF",
                                                   "VER",  "SFLIST", "TSTART", "VSEL"};
  return kSetupOnly.count(name) > 0;
}

bool IsTrackingOnly(const std::string& name) {
  return name == "TX" || name == "BX" || name == "TSTOP";
}

// The 3-character revision PHINF 0001 reports, from the .rom's 16-bit revision.
std::string RevisionText(std::uint16_t revision) {
  std::string text = std::to_string(revision % 1000);
  while (text.size() < 3) text.insert(text.begin(), '0');
  return text;
}

// Whether a client's uploaded definition is the scenario tool's: the same part number when both
// have one, else the same markers (within 0.05 mm, in order).
bool SameTool(const ndi::ToolGeometry& uploaded, const ndi::ToolGeometry& tool) {
  if (!uploaded.part_number.empty() && !tool.part_number.empty()) {
    return uploaded.part_number == tool.part_number;
  }
  if (uploaded.markers_mm.size() != tool.markers_mm.size()) return false;
  for (std::size_t i = 0; i < tool.markers_mm.size(); ++i) {
    if ((uploaded.markers_mm[i] - tool.markers_mm[i]).norm() > 0.05) return false;
  }
  return true;
}

constexpr int kVolumeCount = 1;  // each simulated model has one measurement volume
constexpr std::string_view kSelectedVolume = "Param.Tracking.Selected Volume";

// A volume number as SET and VSEL take it (decimal, or 0x-prefixed hex for SET), when it is one
// of the model's volumes; nullopt otherwise.
std::optional<int> ParseVolume(std::string_view text) {
  int base = 10;
  if (text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X')) {
    text.remove_prefix(2);
    base = 16;
  }
  if (text.empty() || text.size() > 4) return std::nullopt;
  int value = 0;
  for (const char c : text) {
    const bool digit = std::isdigit(static_cast<unsigned char>(c));
    if (!digit && !(base == 16 && std::isxdigit(static_cast<unsigned char>(c)))) {
      return std::nullopt;
    }
    value = value * base + (digit ? c - '0' : std::toupper(c) - 'A' + 10);
  }
  if (value < 1 || value > kVolumeCount) return std::nullopt;
  return value;
}

}  // namespace

NdiDevice::NdiDevice(Scenario scenario) : scenario_(std::move(scenario)) {
  counter_rate_hz_ = std::max(60.0, scenario_.tracker.frame_rate_hz);
}

std::int64_t NdiDevice::MeasurementIndexAt(double t_s) const {
  return static_cast<std::int64_t>(std::floor(t_s * scenario_.tracker.frame_rate_hz + 1e-9));
}

double NdiDevice::MeasurementTime(std::int64_t k) const {
  return static_cast<double>(k) / scenario_.tracker.frame_rate_hz;
}

std::uint32_t NdiDevice::FrameNumberOf(std::int64_t k) const {
  const double counts = (MeasurementTime(k) - counter_zero_s_) * counter_rate_hz_;
  return static_cast<std::uint32_t>(std::max<long long>(0, std::llround(counts)));
}

void NdiDevice::ResetHandles() {
  handles_.clear();
  mode_ = NdiMode::kSetup;
}

std::string NdiDevice::Handle(std::string_view line, double t_s) {
  ++commands_;
  const ndi::Result<ndi::Command> command = ndi::ParseCommand(line);
  std::string reply;
  if (!command) {
    switch (command.error().kind) {
      case ndi::DecodeError::Kind::kBadCrc:
        reply = Error(DeviceError::kBadCommandCrc);
        break;
      case ndi::DecodeError::Kind::kTruncated:
        reply = Error(DeviceError::kCommandTooShort);
        break;
      default:
        reply = Error(DeviceError::kInvalidCommand);
    }
  } else {
    reply = Dispatch(command->name, command->parameters, t_s);
  }
  if (reply.rfind("ERROR", 0) == 0) ++errors_;
  return reply;
}

std::string NdiDevice::Dispatch(const std::string& name, const std::string& params, double t) {
  if (IsSetupOnly(name) && mode_ != NdiMode::kSetup)
    return Error(DeviceError::kInvalidInCurrentMode);
  if (IsTrackingOnly(name) && mode_ != NdiMode::kTracking) {
    return Error(DeviceError::kInvalidInCurrentMode);
  }
  const TrackerModel& model = scenario_.tracker;

  if (name == "INIT") {
    ResetHandles();
    return Okay();
  }
  if (name == "RESET") {
    if (!params.empty() && params != "0" && params != "1")
      return Error(DeviceError::kParameterOutOfRange);
    ResetHandles();
    comm_ = CommSettings{};
    selected_volume_ = 1;
    counter_zero_s_ = MeasurementTime(MeasurementIndexAt(t));
    return ndi::FormatAsciiReply("RESET");
  }
  if (name == "COMM") {
    static const int kBauds[] = {9600, 14400, 19200, 38400, 57600, 115200, 921600, 1228739};
    if (params.size() != 5) return Error(DeviceError::kBadCommParameters);
    const char b = static_cast<char>(std::toupper(params[0]));
    const bool baud_ok = (b >= '0' && b <= '7') || b == 'A';
    if (!baud_ok || (params[1] != '0' && params[1] != '1') || params[2] < '0' || params[2] > '2' ||
        (params[3] != '0' && params[3] != '1') || (params[4] != '0' && params[4] != '1')) {
      return Error(DeviceError::kBadCommParameters);
    }
    CommSettings settings;
    settings.baud_code = b == 'A' ? 10 : b - '0';
    settings.baud = b == 'A' ? 230400 : kBauds[b - '0'];
    settings.data_bits = params[1] == '0' ? 8 : 7;
    settings.parity = "NOE"[params[2] - '0'];
    settings.stop_bits = params[3] == '0' ? 1 : 2;
    settings.handshake = params[4] == '1';
    comm_ = settings;
    ++comm_count_;
    return Okay();  // at the old settings; the client switches after it
  }
  if (name == "VER") {
    const std::string option = params.empty() ? "0" : params;
    if (option == "5") return ndi::FormatAsciiReply("012");
    if (option.size() != 1 || option[0] < '0' || option[0] > '4') {
      return Error(DeviceError::kParameterOutOfRange);
    }
    std::string type = model.firmware.substr(0, model.firmware.find(" Rev"));
    if (type == model.firmware) type = model.firmware.substr(0, model.firmware.rfind(' '));
    std::vector<std::string> lines = {type + " Control Firmware", "NDI S/N: P9-SIM001"};
    if (option == "0" || option == "4") lines.push_back("Characterization Date: 01/01/26");
    lines.push_back("Freeze Tag: " + model.firmware);
    lines.push_back("Freeze Date: 01/01/26");
    lines.push_back("(C) Northern Digital Inc.");
    return ndi::EncodeVerReply(lines);
  }
  if (name == "APIREV") {
    return ndi::EncodeApiRevReply({'G', model.name == "vega" ? 3 : 1, 4});
  }
  if (name == "GETINFO" || name == "GET" || name == "SET") return UserParameter(name, params);
  if (name == "VSEL") {
    const std::optional<int> volume = ParseVolume(params);
    if (!volume) return Error(DeviceError::kUnableToSelectVolume);
    selected_volume_ = *volume;
    ++volumes_selected_;
    return Okay();
  }
  if (name == "BEEP") {
    if (params.size() != 1 || params[0] < '1' || params[0] > '9') {
      return Error(DeviceError::kParameterOutOfRange);
    }
    return ndi::FormatAsciiReply("1");
  }
  if (name == "SFLIST") {
    const std::string option = params.empty() ? "00" : params;
    if (option == "00") return ndi::FormatAsciiReply("00000006");  // passive ports, volumes
    if (option == "01") return ndi::FormatAsciiReply("0");         // no wired ports
    if (option == "02") return ndi::FormatAsciiReply("9");         // passive/wireless handles
    return Error(DeviceError::kParameterOutOfRange);
  }
  if (name == "PHRQ") {
    if (params.size() != 14) return Error(DeviceError::kWrongParameterCount);
    for (std::uint8_t h = 1; h != 0; ++h) {
      if (handles_.count(h) == 0) {
        handles_[h] = PortHandle{};
        return ndi::EncodePhrqReply(h);
      }
    }
    return Error(DeviceError::kAllHandlesAllocated);
  }
  if (name == "PVWR") return Pvwr(params);
  if (name == "PINIT") return Pinit(params);
  if (name == "PENA" || name == "PDIS" || name == "PHF") {
    const std::optional<unsigned> handle = Hex(std::string_view(params).substr(0, 2), 2);
    if (!handle) return Error(DeviceError::kWrongParameterCount);
    const auto it = handles_.find(static_cast<std::uint8_t>(*handle));
    if (it == handles_.end()) return Error(DeviceError::kInvalidPortHandle);
    PortHandle& port = it->second;
    if (name == "PHF") {
      if (params.size() != 2) return Error(DeviceError::kWrongParameterCount);
      handles_.erase(it);
      return Okay();
    }
    if (name == "PDIS") {
      if (params.size() != 2) return Error(DeviceError::kWrongParameterCount);
      if (!port.initialized) return Error(DeviceError::kPortHandleNotInitialized);
      port.enabled = false;
      return Okay();
    }
    if (params.size() != 3) return Error(DeviceError::kWrongParameterCount);
    const char priority = static_cast<char>(std::toupper(params[2]));
    if (priority != 'S' && priority != 'D' && priority != 'B') {
      return Error(DeviceError::kInvalidModeOrPriority);
    }
    if (!port.initialized) return Error(DeviceError::kPortHandleNotInitialized);
    port.enabled = true;
    port.priority = priority;
    return Okay();
  }
  if (name == "PHSR") return Phsr(params);
  if (name == "PHINF") return Phinf(params);
  if (name == "TSTART") {
    if (!params.empty() && params != "80") return Error(DeviceError::kParameterOutOfRange);
    if (params == "80") counter_zero_s_ = MeasurementTime(MeasurementIndexAt(t));
    mode_ = NdiMode::kTracking;
    return Okay();
  }
  if (name == "TSTOP") {
    mode_ = NdiMode::kSetup;
    return Okay();
  }
  if (name == "TX") return Tracking(false, params, t);
  if (name == "BX") return Tracking(true, params, t);
  return Error(DeviceError::kInvalidCommand);
}

std::string NdiDevice::UserParameter(const std::string& name, const std::string& params) {
  // GETINFO describes parameters; none is described here, so it stays ERROR34 (the ndicapi
  // probe then falls back to VER, as with older firmware).
  if (name == "GETINFO") return Error(DeviceError::kUserParameterDoesNotExist);
  if (name == "GET") {
    if (params != kSelectedVolume) return Error(DeviceError::kUserParameterDoesNotExist);
    std::string reply(kSelectedVolume);
    reply += "=";
    reply += std::to_string(selected_volume_);
    return ndi::FormatAsciiReply(reply);
  }
  const std::size_t equals = params.find('=');
  if (equals == std::string::npos) return Error(DeviceError::kInvalidCommand);
  if (std::string_view(params).substr(0, equals) != kSelectedVolume) {
    return Error(DeviceError::kUserParameterDoesNotExist);
  }
  const std::optional<int> volume = ParseVolume(std::string_view(params).substr(equals + 1));
  if (!volume) return Error(DeviceError::kValueOutOfRange);
  selected_volume_ = *volume;
  ++volumes_selected_;
  return Okay();
}

std::string NdiDevice::Pvwr(const std::string& params) {
  const ndi::Result<ndi::PvwrWrite> write = ndi::ParsePvwrParameters(params);
  if (!write) return Error(DeviceError::kParameterOutOfRange);
  const auto it = handles_.find(write->handle);
  if (it == handles_.end()) return Error(DeviceError::kInvalidPortHandle);
  PortHandle& port = it->second;
  const std::size_t end = write->chunk.address + ndi::kPvwrChunkSize;
  if (port.image.size() < end) port.image.resize(end, 0);
  std::copy(write->chunk.bytes.begin(), write->chunk.bytes.end(),
            port.image.begin() + write->chunk.address);
  // Occupied from the first chunk; any earlier initialisation is lost (API p.118).
  port.occupied = true;
  port.initialized = false;
  port.enabled = false;
  port.definition.reset();
  port.tool_index.reset();
  return Okay();
}

std::string NdiDevice::Pinit(const std::string& params) {
  const std::optional<unsigned> handle = Hex(params, 2);
  if (!handle) return Error(DeviceError::kWrongParameterCount);
  const auto it = handles_.find(static_cast<std::uint8_t>(*handle));
  if (it == handles_.end()) return Error(DeviceError::kInvalidPortHandle);
  PortHandle& port = it->second;
  if (!port.occupied) return Error(DeviceError::kNoToolAssigned);
  try {
    port.definition = ndi::ParseRom(port.image, "PVWR image of handle " + params).geometry;
  } catch (const std::exception&) {
    return Error(DeviceError::kToolDefinitionError);  // signature, size or checksum
  }
  port.tool_index.reset();
  for (std::size_t i = 0; i < scenario_.tools.size(); ++i) {
    if (SameTool(*port.definition, scenario_.tools[i].geometry)) {
      port.tool_index = i;
      break;
    }
  }
  port.initialized = true;
  return Okay();
}

std::string NdiDevice::Phsr(const std::string& params) {
  const std::string option = params.empty() ? "00" : params;
  if (option.size() != 2 || option[0] != '0' || option[1] < '0' || option[1] > '4') {
    return Error(DeviceError::kParameterOutOfRange);
  }
  std::vector<ndi::PhsrEntry> entries;
  for (const auto& [handle, port] : handles_) {
    bool listed = false;
    switch (option[1]) {
      case '0':
        listed = true;
        break;
      case '1':
        listed = !port.occupied;  // allocated but holding no tool: to be freed
        break;
      case '2':
        listed = port.occupied && !port.initialized;
        break;
      case '3':
        listed = port.initialized && !port.enabled;
        break;
      default:
        listed = port.enabled;
    }
    if (!listed) continue;
    ndi::PhsrEntry entry;
    entry.handle = handle;
    entry.status.bits = (port.occupied ? ndi::SetupPortStatus::kOccupied : 0) |
                        (port.initialized ? ndi::SetupPortStatus::kInitialized : 0) |
                        (port.enabled ? ndi::SetupPortStatus::kEnabled : 0);
    entries.push_back(entry);
  }
  return ndi::EncodePhsrReply(entries);
}

std::string NdiDevice::Phinf(const std::string& params) {
  if (params.size() != 2 && params.size() != 6) return Error(DeviceError::kWrongParameterCount);
  const std::optional<unsigned> handle = Hex(std::string_view(params).substr(0, 2), 2);
  std::optional<unsigned> option =
      params.size() == 6 ? Hex(std::string_view(params).substr(2), 4) : std::optional<unsigned>(1u);
  if (!handle || !option) return Error(DeviceError::kWrongParameterCount);
  if (*option == 0) option = 1;
  if (*option > 0x7F) return Error(DeviceError::kParameterOutOfRange);
  const auto it = handles_.find(static_cast<std::uint8_t>(*handle));
  if (it == handles_.end()) return Error(DeviceError::kInvalidPortHandle);
  const PortHandle& port = it->second;
  ndi::PhinfReply reply;
  if (!port.occupied) {
    reply.unoccupied = true;
    return ndi::EncodePhinfReply(reply, static_cast<std::uint16_t>(*option));
  }
  // Before PINIT the definition is not unpacked yet; identity comes from the raw image then.
  ndi::ToolGeometry geometry;
  if (port.definition) {
    geometry = *port.definition;
  } else {
    try {
      geometry = ndi::ParseRom(port.image, "PVWR image").geometry;
    } catch (const std::exception&) {
    }
  }
  ndi::PhinfToolInfo info;
  info.main_type = geometry.main_type;
  info.subtype = geometry.subtype;
  info.manufacturer = geometry.manufacturer;
  info.manufacturer.resize(12, ' ');
  info.revision = RevisionText(geometry.revision);
  info.serial_number = geometry.serial_number;
  info.port_status.bits = (port.occupied ? ndi::SetupPortStatus::kOccupied : 0) |
                          (port.initialized ? ndi::SetupPortStatus::kInitialized : 0) |
                          (port.enabled ? ndi::SetupPortStatus::kEnabled : 0);
  reply.tool_info = info;
  reply.current_flags = 0;
  std::string part = geometry.part_number;
  part.resize(20, ' ');
  reply.part_number = part;
  reply.switches_and_leds = 0;
  reply.marker_type = geometry.marker_type;
  reply.location = "P9SIM001" + std::string("0") + "1" + "00" + "00";  // wireless, port 00
  reply.gpio_states = 0;
  return ndi::EncodePhinfReply(reply, static_cast<std::uint16_t>(*option));
}

std::string NdiDevice::Tracking(bool binary, const std::string& params, double t) {
  std::uint16_t option = ndi::reply_option::kTransforms;
  if (!params.empty()) {
    const std::optional<unsigned> parsed = Hex(params, 4);
    if (!parsed) return Error(DeviceError::kParameterOutOfRange);
    option = static_cast<std::uint16_t>(*parsed == 0 ? ndi::reply_option::kTransforms : *parsed);
  }
  constexpr std::uint16_t kSupported = ndi::reply_option::kTransforms |
                                       ndi::reply_option::kReportOutOfVolume |
                                       ndi::reply_option::kStrayPassiveMarkers;
  if (option & ~kSupported) return Error(DeviceError::kFeatureNotAvailable);
  const bool report_out_of_volume = option & ndi::reply_option::kReportOutOfVolume;

  const std::int64_t k = MeasurementIndexAt(t);
  const double measured_at = MeasurementTime(k);
  const std::uint32_t frame = FrameNumberOf(k);
  ndi::TrackingReply reply;
  for (const auto& [handle, port] : handles_) {
    if (!port.initialized) continue;  // tools never loaded are not reported
    if (!port.enabled) {
      reply.handles.push_back(ndi::DisabledRecord(handle));
      continue;
    }
    std::uint32_t port_status = ndi::TrackingPortStatus::kOccupied |
                                ndi::TrackingPortStatus::kInitialized |
                                ndi::TrackingPortStatus::kEnabled;
    if (!port.tool_index) {  // a definition of a tool that is not in the room
      reply.handles.push_back(ndi::MissingRecord(handle, port_status, frame));
      continue;
    }
    const std::size_t index = *port.tool_index;
    const SimulatedTool& tool = scenario_.tools[index];
    if (tool.DisabledAt(measured_at)) {
      reply.handles.push_back(ndi::DisabledRecord(handle));
      continue;
    }
    if (tool.HiddenAt(measured_at)) {
      reply.handles.push_back(ndi::MissingRecord(handle, port_status, frame));
      continue;
    }
    const Rigid3 tool_to_tracker = scenario_.ToolToTracker(index, measured_at);
    std::vector<Eigen::Vector3d> markers_in_tracker;
    for (const Eigen::Vector3d& marker : tool.geometry.markers_mm) {
      markers_in_tracker.push_back(tool_to_tracker * marker);
    }
    const VolumeState volume = ClassifyMarkers(scenario_.tracker.volume, markers_in_tracker,
                                               tool.geometry.minimum_markers);
    if (volume == VolumeState::kOutside) port_status |= ndi::TrackingPortStatus::kOutOfVolume;
    if (volume == VolumeState::kPartiallyOutside) {
      port_status |= ndi::TrackingPortStatus::kPartiallyOutOfVolume;
    }
    if (volume != VolumeState::kInside && !report_out_of_volume) {
      reply.handles.push_back(ndi::MissingRecord(handle, port_status, frame));
      continue;
    }
    // The same measurement whenever it is polled: the noise depends on (seed, tool, k) only.
    std::seed_seq seeds{static_cast<std::uint32_t>(scenario_.seed),
                        static_cast<std::uint32_t>(scenario_.seed >> 32),
                        static_cast<std::uint32_t>(index), static_cast<std::uint32_t>(k),
                        static_cast<std::uint32_t>(static_cast<std::uint64_t>(k) >> 32)};
    std::mt19937_64 rng(seeds);
    const MarkerMeasurement measurement = MeasureTool(tool.geometry.markers_mm, tool_to_tracker,
                                                      scenario_.tracker.marker_noise_rms_mm, rng);
    reply.handles.push_back(ndi::ValidRecord(handle, measurement.measured_tool_to_tracker,
                                             measurement.rms_error_mm, port_status, frame));
  }
  std::string bytes;
  if (binary) {
    const std::vector<std::uint8_t> encoded = ndi::EncodeBxReply(reply, option);
    bytes.assign(encoded.begin(), encoded.end());
  } else {
    bytes = ndi::EncodeTxReply(reply, option);
  }
  return InjectFaults(std::move(bytes), binary);
}

std::string NdiDevice::InjectFaults(std::string reply, bool binary) {
  const FaultInjection& faults = scenario_.faults;
  if (faults.bad_crc_fraction <= 0 && faults.truncated_fraction <= 0) return reply;
  std::seed_seq seeds{static_cast<std::uint32_t>(scenario_.seed), 0xFA017u,
                      static_cast<std::uint32_t>(fault_draws_++)};
  std::mt19937_64 rng(seeds);
  const double u = std::uniform_real_distribution<double>(0, 1)(rng);
  if (u < faults.bad_crc_fraction) {
    ++corrupted_;
    if (binary) {
      reply.back() = static_cast<char>(reply.back() ^ 0x5A);  // the body CRC's high byte
    } else {
      // Text + 4 CRC digits + CR: write a CRC that cannot match.
      const std::string text = reply.substr(0, reply.size() - 5);
      reply = text + ndi::Crc16Hex(static_cast<std::uint16_t>(ndi::Crc16(text) ^ 0x5A5A)) + "\r";
    }
  } else if (u < faults.bad_crc_fraction + faults.truncated_fraction) {
    ++corrupted_;
    reply.resize(reply.size() / 2);
  }
  return reply;
}

}  // namespace ostnav::sim
