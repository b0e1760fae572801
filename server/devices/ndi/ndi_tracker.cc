#include "server/devices/ndi/ndi_tracker.h"

#include "core/clock.h"
#include "core/logging.h"
#include "core/tcp.h"
#include "ndi/bx_reply.h"
#include "ndi/port_handle_replies.h"
#include "ndi/rom_writer.h"
#include "ndi/tool_geometry_json.h"
#include "ndi/tx_reply.h"
#include "ndi/version_replies.h"
#include "server/devices/ndi/serial_port.h"
#include "server/devices/ndi/usb_discovery.h"

#include <algorithm>
#include <cstdio>
#include <span>
#include <stdexcept>

namespace ostnav::server {
namespace {

// Every client polls with transforms, out-of-volume poses reported (not withheld).
constexpr std::uint16_t kPollOption = ndi::reply_option::kDefault;  // 0x0801
constexpr const char* kPollParameters = "0801";
// PHRQ for a passive (wireless) tool: any device, any system type, wireless, any port.
constexpr const char* kPassiveToolRequest = "*********1****";
constexpr std::uint8_t kReferenceMainType = 0x01;

std::string Hex2(std::uint8_t value) {
  char text[3];
  std::snprintf(text, sizeof text, "%02X", value);
  return text;
}

std::span<const std::uint8_t> Bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// A tool defined by our JSON geometry is uploaded as a .rom built from it. Parsing the built
// image back gives the geometry exactly as the device holds it (float32) for the PHINF check.
ndi::RomFile RomFromJsonGeometry(const ToolConfig& tool) {
  std::string source = tool.geometry->string();
  try {
    const ndi::ToolGeometry geometry = ndi::LoadToolGeometryJson(*tool.geometry);
    source += " (as .rom)";
    return ndi::ParseRom(ndi::BuildRom(geometry), source);
  } catch (const std::exception& e) {
    // Unreadable, malformed or unusable geometry is a configuration error of this tool.
    std::string message = "tool '";
    message += tool.name;
    message += "': ";
    message += e.what();
    throw std::invalid_argument(message);
  }
}

}  // namespace

double NdiTracker::FrameRateHz(NdiModel model) {
  switch (model) {
    case NdiModel::kVicra:
      return 20;
    case NdiModel::kSpectra:
    case NdiModel::kVega:
      return 60;
  }
  return 20;
}

std::vector<NdiToolDefinition> NdiTracker::LoadTools(const std::vector<ToolConfig>& tools) {
  std::vector<NdiToolDefinition> loaded;
  for (const ToolConfig& tool : tools) {
    if (tool.rom) {
      loaded.push_back({tool.name, ndi::LoadRomFile(*tool.rom)});
    } else if (tool.geometry) {
      loaded.push_back({tool.name, RomFromJsonGeometry(tool)});
    } else {
      std::string message = "tool '";
      message += tool.name;
      message += "': neither a \"rom\" nor a \"geometry\"";
      throw std::invalid_argument(message);
    }
  }
  return loaded;
}

std::vector<NdiToolDefinition> NdiTracker::ToolsFromConfig(const DeviceSetConfig& set,
                                                           const std::string& device) {
  std::vector<ToolConfig> mine;
  for (const ToolConfig& tool : set.tools) {
    if (tool.device == device) mine.push_back(tool);
  }
  return LoadTools(mine);
}

NdiTracker::NdiTracker(NdiDeviceConfig config, std::vector<NdiToolDefinition> tools,
                       NdiFrameCallback callback, NdiTrackerTiming timing)
    : config_(std::move(config)),
      tools_(std::move(tools)),
      callback_(std::move(callback)),
      timing_(timing),
      handles_(tools_.size(), 0) {
  if (config_.transport == NdiTransport::kSerial && !config_.serial) {
    throw std::invalid_argument("NDI device: transport serial without serial settings");
  }
  if (config_.transport == NdiTransport::kTcp && !config_.tcp) {
    throw std::invalid_argument("NDI device: transport tcp without tcp settings");
  }
  if (config_.serial && CommCodeForBaud(config_.serial->baud) < 0) {
    throw std::invalid_argument("NDI device: baud " + std::to_string(config_.serial->baud) +
                                " is not one of the COMM command's rates");
  }
  if (tools_.empty()) throw std::invalid_argument("NDI device: no tools to track");
  if (!callback_) throw std::invalid_argument("NDI device: no callback for the poses");
}

NdiTracker::~NdiTracker() {
  Stop();
}

void NdiTracker::Start() {
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = std::thread([this] { Run(); });
}

void NdiTracker::Stop() {
  {
    std::lock_guard<std::mutex> lock(stop_mutex_);
    stop_ = true;
  }
  stop_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool NdiTracker::WaitOrStop(double seconds) {
  std::unique_lock<std::mutex> lock(stop_mutex_);
  return !stop_cv_.wait_for(lock, std::chrono::duration<double>(seconds),
                            [this] { return stop_.load(); });
}

void NdiTracker::Run() {
  double backoff_s = timing_.backoff_initial_s;
  bool recovering = false;  // the device was lost and has not come back yet
  double lost_at_s = 0;
  while (!stop_) {
    std::unique_ptr<NdiConnection> link;
    try {
      link = Open();
      BringUp(*link);
      tracking_ = true;
      if (recovering) {
        ++counters_.reconnects;
        OSTNAV_LOG_WARNING("NDI tracker on " << link->stream().Describe()
                                             << " recovered at t=" << NowSeconds() << " s, after "
                                             << NowSeconds() - lost_at_s << " s");
      } else {
        OSTNAV_LOG_INFO("NDI tracker on " << link->stream().Describe() << " tracking "
                                          << tools_.size() << " tools");
      }
      recovering = false;
      backoff_s = timing_.backoff_initial_s;
      TrackUntilLost(*link);  // returns only when stopped
      Shutdown(*link);
      tracking_ = false;
      return;
    } catch (const std::exception& e) {
      const bool was_tracking = tracking_.exchange(false);
      serial_ = nullptr;
      link.reset();
      if (stop_) break;
      const double now_s = NowSeconds();
      if (was_tracking) {
        ++counters_.losses;
        recovering = true;
        lost_at_s = now_s;
        DeliverAllMissing(now_s);
        OSTNAV_LOG_WARNING("NDI tracker lost at t=" << now_s << " s: " << e.what()
                                                    << "; every tool MISSING, reconnecting");
      } else {
        ++counters_.bring_up_failures;
        OSTNAV_LOG_WARNING("NDI tracker bring-up failed: " << e.what() << "; retrying in "
                                                           << backoff_s << " s");
      }
      if (!WaitOrStop(backoff_s)) break;
      backoff_s = std::min(2 * backoff_s, timing_.backoff_max_s);
    }
  }
  serial_ = nullptr;
}

std::unique_ptr<NdiConnection> NdiTracker::Open() {
  if (config_.transport == NdiTransport::kTcp) {
    serial_ = nullptr;
    return std::make_unique<NdiConnection>(
        TcpConnect(config_.tcp->host, config_.tcp->port, timing_.tcp_connect_timeout_s),
        counters_.link);
  }
  const std::string path = config_.serial->port == "auto"
                               ? ResolveAutoSerialPort(config_.serial->usb_ids)
                               : config_.serial->port;
  std::unique_ptr<SerialPort> port = SerialPort::Open(path);
  serial_ = port.get();
  return std::make_unique<NdiConnection>(std::move(port), counters_.link);
}

void NdiTracker::BringUp(NdiConnection& link) {
  Initialize(link);
  if (serial_) {
    // COMM <baud code><8 data bits><no parity><1 stop bit><handshake>; the OKAY comes at the
    // old rate, the host switches about 100 ms later (API p.59).
    const int baud = config_.serial->baud;
    const bool handshake = config_.serial->hardware_handshake;
    std::string parameters = std::to_string(CommCodeForBaud(baud));
    parameters += "000";
    parameters += handshake ? "1" : "0";
    link.CommandOkay("COMM", parameters, timing_.command_timeout_s);
    if (!WaitOrStop(0.1)) throw IoError("stopped");
    serial_->Configure(baud, handshake);
  }

  const std::string ver = link.CommandFrame("VER", "4", timing_.command_timeout_s);
  const ndi::Result<ndi::VersionInfo> version = ndi::DecodeVerReply(ver);
  if (!version) link.ThrowDecodeError(version.error(), "VER");
  link.CountGoodReply();
  std::string lines;
  for (const std::string& line : version->lines) {
    if (!lines.empty()) lines += " | ";
    lines += line;
  }
  OSTNAV_LOG_INFO("NDI VER 4: " << lines);

  const std::string apirev = link.CommandFrame("APIREV", "", timing_.command_timeout_s);
  const ndi::Result<ndi::ApiRevision> revision = ndi::DecodeApiRevReply(apirev);
  if (!revision) link.ThrowDecodeError(revision.error(), "APIREV");
  link.CountGoodReply();
  OSTNAV_LOG_INFO("NDI APIREV " << revision->family << "." << revision->major << "."
                                << revision->minor);

  if (config_.volume) {
    // The user parameter first (PLUS does the same), the deprecated VSEL where it is unknown.
    const std::string n = std::to_string(*config_.volume);
    try {
      link.CommandOkay("SET", "Param.Tracking.Selected Volume=" + n, timing_.command_timeout_s);
    } catch (const DeviceErrorReply& e) {
      OSTNAV_LOG_INFO("NDI SET of the volume refused (" << e.what() << "); trying VSEL");
      link.CommandOkay("VSEL", n, timing_.command_timeout_s);
    }
    OSTNAV_LOG_INFO("NDI measurement volume " << n << " selected");
  }

  LoadToolDefinitions(link);
  link.CommandOkay("TSTART", "", timing_.command_timeout_s);
}

void NdiTracker::Initialize(NdiConnection& link) {
  try {
    link.CommandOkay("INIT", "", timing_.command_timeout_s);
    return;
  } catch (const ConnectionClosed&) {
    throw;
  } catch (const std::exception& e) {
    if (!serial_) throw;
    // The device may still be at another baud rate (a previous session's COMM): a break puts it
    // back to 9600 8N1 and it answers RESET (API p.37).
    OSTNAV_LOG_WARNING("NDI INIT failed (" << e.what() << "); sending a serial break");
  }
  serial_->Configure(9600, false);
  serial_->SendBreak();
  const std::string frame = link.ReadFrame(timing_.reset_timeout_s);
  const ndi::Result<ndi::AsciiReply> reset = ndi::DecodeAsciiReply(frame);
  if (!reset) link.ThrowDecodeError(reset.error(), "RESET after break");
  link.CountGoodReply();
  if (reset->text != "RESET") {
    throw IoError("expected RESET after a serial break, got '" + std::string(reset->text) + "'");
  }
  link.CommandOkay("INIT", "", timing_.command_timeout_s);
}

void NdiTracker::LoadToolDefinitions(NdiConnection& link) {
  const double timeout_s = timing_.command_timeout_s;
  auto handles_listed = [&](const char* option) {
    const std::string frame = link.CommandFrame("PHSR", option, timeout_s);
    ndi::Result<std::vector<ndi::PhsrEntry>> entries = ndi::DecodePhsrReply(frame);
    if (!entries) link.ThrowDecodeError(entries.error(), "PHSR");
    link.CountGoodReply();
    return std::move(entries).value();
  };

  // Stale handles (a previous session's, or after a device reset) are freed first.
  for (const ndi::PhsrEntry& entry : handles_listed("01")) {
    link.CommandOkay("PHF", Hex2(entry.handle), timeout_s);
  }

  for (std::size_t i = 0; i < tools_.size(); ++i) {
    const std::string frame = link.CommandFrame("PHRQ", kPassiveToolRequest, timeout_s);
    const ndi::Result<std::uint8_t> handle = ndi::DecodePhrqReply(frame);
    if (!handle) link.ThrowDecodeError(handle.error(), "PHRQ for " + tools_[i].name);
    link.CountGoodReply();
    handles_[i] = *handle;
    std::string what = "PVWR of " + tools_[i].name;
    for (const std::string& line : ndi::PvwrCommands(*handle, tools_[i].rom.bytes)) {
      link.SendLineOkay(line, what, timeout_s);
    }
  }

  auto tool_of_handle = [&](std::uint8_t handle) -> const NdiToolDefinition* {
    for (std::size_t i = 0; i < tools_.size(); ++i) {
      if (handles_[i] == handle) return &tools_[i];
    }
    return nullptr;
  };

  for (const ndi::PhsrEntry& entry : handles_listed("02")) {
    try {
      link.CommandOkay("PINIT", Hex2(entry.handle), timeout_s);
    } catch (const DeviceErrorReply& e) {
      const NdiToolDefinition* tool = tool_of_handle(entry.handle);
      throw DeviceErrorReply("PINIT of handle " + Hex2(entry.handle) +
                                 (tool ? " (" + tool->name + ")" : "") +
                                 " failed, the device refused the tool definition: " + e.what(),
                             e.code());
    }
  }
  for (const ndi::PhsrEntry& entry : handles_listed("03")) {
    const NdiToolDefinition* tool = tool_of_handle(entry.handle);
    const bool reference = tool && tool->rom.geometry.main_type == kReferenceMainType;
    link.CommandOkay("PENA", Hex2(entry.handle) + (reference ? "S" : "D"), timeout_s);
  }

  for (std::size_t i = 0; i < tools_.size(); ++i) {
    const std::string frame = link.CommandFrame("PHINF", Hex2(handles_[i]) + "0001", timeout_s);
    const ndi::Result<ndi::PhinfReply> info = ndi::DecodePhinfReply(frame, 0x0001);
    if (!info) link.ThrowDecodeError(info.error(), "PHINF for " + tools_[i].name);
    link.CountGoodReply();
    if (info->unoccupied || !info->tool_info) {
      throw IoError("tool " + tools_[i].name + " (handle " + Hex2(handles_[i]) +
                    ") is unoccupied after loading its definition");
    }
    const ndi::PhinfToolInfo& identity = *info->tool_info;
    const ndi::ToolGeometry& rom = tools_[i].rom.geometry;
    OSTNAV_LOG_INFO("NDI tool " << tools_[i].name << " on handle " << Hex2(handles_[i])
                                << ": main type " << Hex2(identity.main_type) << ", "
                                << ndi::TrimTrailing(identity.manufacturer) << " rev "
                                << identity.revision << ", serial " << std::hex
                                << identity.serial_number << std::dec << ", port status 0x"
                                << std::hex << identity.port_status.bits << std::dec);
    if (identity.main_type != rom.main_type || identity.serial_number != rom.serial_number) {
      OSTNAV_LOG_WARNING("NDI tool " << tools_[i].name << ": the device reports main type "
                                     << Hex2(identity.main_type) << " serial " << std::hex
                                     << identity.serial_number << ", the .rom says "
                                     << Hex2(rom.main_type) << " serial " << rom.serial_number
                                     << std::dec);
    }
    if (!identity.port_status.enabled()) {
      throw IoError("tool " + tools_[i].name + " (handle " + Hex2(handles_[i]) +
                    ") is not enabled after PENA");
    }
  }
}

void NdiTracker::TrackUntilLost(NdiConnection& link) {
  FrameClock clock;
  have_last_frame_ = false;
  frame_step_ = 0;
  // Poll a little faster than the device measures, so that no frame is missed when the two
  // clocks drift; a frame seen twice is delivered once.
  const double period_s = 1.0 / (1.2 * FrameRateHz(config_.model));
  int misses = 0;
  double next_s = NowSeconds();
  while (!stop_) {
    switch (PollOnce(link, clock)) {
      case PollOutcome::kReply:
        misses = 0;
        break;
      case PollOutcome::kDropped:  // the device is there; the reply was damaged
        break;
      case PollOutcome::kNoReply:
        if (++misses >= timing_.loss_timeouts) {
          throw IoError(std::to_string(misses) + " polls in a row without a reply");
        }
        break;
    }
    next_s += period_s;
    const double now_s = NowSeconds();
    if (next_s < now_s) next_s = now_s;  // late (a timeout): do not try to catch up in a burst
    if (!WaitOrStop(next_s - now_s)) return;
  }
}

NdiTracker::PollOutcome NdiTracker::PollOnce(NdiConnection& link, FrameClock& clock) {
  const bool binary = config_.reply_format == NdiReplyFormat::kBx;
  std::string frame;
  try {
    frame = link.CommandFrame(binary ? "BX" : "TX", kPollParameters, timing_.poll_timeout_s);
  } catch (const ReplyTimeout&) {
    return PollOutcome::kNoReply;
  } catch (const ReplyDropped& e) {
    OSTNAV_LOG_DEBUG("NDI reply dropped: " << e.what());
    return e.kind() == ndi::DecodeError::Kind::kTruncated ? PollOutcome::kNoReply
                                                          : PollOutcome::kDropped;
  }
  const double receive_s = NowSeconds();
  const ndi::Result<ndi::TrackingReply> reply = binary
                                                    ? ndi::DecodeBxReply(Bytes(frame), kPollOption)
                                                    : ndi::DecodeTxReply(frame, kPollOption);
  if (!reply) {
    try {
      link.ThrowDecodeError(reply.error(), binary ? "BX" : "TX");
    } catch (const ReplyDropped& e) {
      OSTNAV_LOG_DEBUG("NDI reply dropped: " << e.what());
      return PollOutcome::kDropped;
    }
    // DeviceErrorReply propagates: the device is not tracking any more (it was reset): bring it
    // up again.
  }
  link.CountGoodReply();
  Deliver(*reply, receive_s, clock);
  return PollOutcome::kReply;
}

void NdiTracker::Deliver(const ndi::TrackingReply& reply, double receive_s, FrameClock& clock) {
  // The frame number of this reply: each record carries one (BX gives each tool its own, a
  // frame apart at most); disabled records carry none.
  bool any_frame = false;
  std::uint32_t frame = 0;
  for (const ndi::HandleRecord& record : reply.handles) {
    if (record.status == ndi::HandleStatus::kDisabled) continue;
    frame = any_frame ? std::max(frame, record.frame_number) : record.frame_number;
    any_frame = true;
  }
  double frame_time_s = receive_s;
  if (any_frame) {
    if (have_last_frame_ && frame == last_frame_) return;  // polled the same frame twice
    if (have_last_frame_ && frame > last_frame_) {
      const std::uint32_t step = frame - last_frame_;
      if (frame_step_ == 0 || step < frame_step_) frame_step_ = step;
      const std::uint32_t frames_advanced = (step + frame_step_ / 2) / frame_step_;
      if (frames_advanced > 1) counters_.dropped_frames += frames_advanced - 1;
    }
    have_last_frame_ = true;
    last_frame_ = frame;
    frame_time_s = clock.Add(frame, receive_s);
  }
  ++counters_.frames;

  std::vector<NdiToolMeasurement> measurements;
  measurements.reserve(tools_.size());
  for (std::size_t i = 0; i < tools_.size(); ++i) {
    NdiToolMeasurement m;
    m.tool_name = tools_[i].name;
    m.port_handle = handles_[i];
    m.host_receive_s = receive_s;
    m.tool_to_tracker.timestamp_s = frame_time_s;
    const ndi::HandleRecord* record = reply.Find(handles_[i]);
    if (record == nullptr) {
      m.tool_to_tracker.status = PoseStatus::kMissing;  // the device did not report it
    } else {
      m.tool_to_tracker.status = ndi::ToPoseStatus(*record);
      m.frame_number = record->frame_number;
      m.port_status = record->port_status;
      if (record->status == ndi::HandleStatus::kValid) {
        m.tool_to_tracker.transform = record->tool_to_tracker;
        m.rms_error_mm = record->rms_error_mm;
      }
    }
    measurements.push_back(std::move(m));
  }
  callback_(measurements);
}

void NdiTracker::DeliverAllMissing(double now_s) {
  std::vector<NdiToolMeasurement> measurements;
  for (std::size_t i = 0; i < tools_.size(); ++i) {
    NdiToolMeasurement m;
    m.tool_name = tools_[i].name;
    m.port_handle = handles_[i];
    m.host_receive_s = now_s;
    m.tool_to_tracker.timestamp_s = now_s;
    m.tool_to_tracker.status = PoseStatus::kMissing;
    measurements.push_back(std::move(m));
  }
  callback_(measurements);
}

void NdiTracker::Shutdown(NdiConnection& link) {
  // Best effort: the device may already be gone.
  try {
    link.CommandOkay("TSTOP", "", timing_.command_timeout_s);
    if (serial_) {
      // Back to 9600 so the next session (ours or another client's) finds the link at its
      // power-up rate (PLUS does the same).
      link.CommandOkay("COMM", "00000", timing_.command_timeout_s);
      serial_->Configure(9600, false);
    }
  } catch (const std::exception& e) {
    OSTNAV_LOG_WARNING("NDI shutdown: " << e.what());
  }
  serial_ = nullptr;
  // Nothing the consumer holds may stay OK once the driver has stopped measuring.
  DeliverAllMissing(NowSeconds());
  OSTNAV_LOG_INFO("NDI tracker stopped");
}

}  // namespace ostnav::server
