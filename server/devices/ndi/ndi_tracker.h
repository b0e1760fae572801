#pragma once
// The NDI Polaris/Vega tracker driver (Combined API): brings the device up, loads the tools'
// .rom definitions (built from our JSON geometry for tools that have no .rom), polls BX (or TX) on
// its own thread at the device's rate and delivers, for every frame, one measurement per tool to a
// callback.
//
//   NdiTracker tracker(device_config, NdiTracker::ToolsFromConfig(set, "Tracker"),
//                      [&](const std::vector<NdiToolMeasurement>& frame) { ... });
//   tracker.Start();            // returns at once; bring-up and tracking run on the thread
//   ...
//   tracker.Stop();             // TSTOP and close (the destructor does it too)
//
// Bring-up (shared/ref/ndi-combined-api.md §2): INIT (on serial, when INIT fails: break, wait for
// RESET, INIT again), COMM to the configured baud and the host port switched after it (serial
// only), VER 4 and APIREV (logged), the volume if configured, PHSR 01 + PHF (stale handles freed),
// PHRQ + PVWR per tool, PHSR 02 + PINIT, PHSR 03 + PENA (S for a reference, D otherwise), PHINF
// (identity logged and checked against the .rom), TSTART.
//
// Polling: BX 0801 (or TX 0801) at 1.2 times the model's rate, so no frame is missed when the
// host's and the device's clocks drift; a frame polled twice is delivered once, and gaps in the
// frame numbers are counted as dropped frames.
//
// Robustness: when the device is lost (stream closed, an ERRORxx to the poll, or
// NdiTrackerTiming::loss_timeouts polls in a row without a reply or with one cut short) every
// tool is delivered MISSING at once, then the driver reconnects with a backoff of 0.1 s doubling
// to 2 s and re-runs the whole bring-up. A reply with a bad CRC or cut short is dropped and
// counted; its frame is simply absent (nothing stale is re-sent as OK). Stop delivers every tool
// MISSING too. The callback runs on the driver's thread and must not throw.
#include "core/device_set_config.h"
#include "core/timed_pose.h"
#include "ndi/rom_file.h"
#include "ndi/status_bits.h"
#include "ndi/tracking_reply.h"
#include "server/devices/ndi/frame_clock.h"
#include "server/devices/ndi/ndi_connection.h"

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace ostnav::server {

class SerialPort;

// One tool the driver loads: its frame name and its NDI definition.
struct NdiToolDefinition {
  std::string name;  // "Stylus": the pose is StylusToTracker
  ndi::RomFile rom;  // uploaded with PVWR
};

// What the driver reports for one tool in one frame.
struct NdiToolMeasurement {
  std::string tool_name;
  std::uint8_t port_handle = 0;
  // tool_to_tracker (ToolToTracker), its status (ndi::ToPoseStatus: OK only for a valid record
  // of a ready port inside the volume) and its time: the frame's time on the process clock from
  // the frame number (FrameClock), or the receive time when the device was lost.
  TimedPose tool_to_tracker;
  double host_receive_s = 0;  // when the reply was complete on the host
  std::uint32_t frame_number = 0;
  double rms_error_mm = 0;  // the device's marker-fit residual (valid records only)
  ndi::TrackingPortStatus port_status;
};

using NdiFrameCallback = std::function<void(const std::vector<NdiToolMeasurement>&)>;

// Device health, readable at any time from any thread.
struct NdiTrackerCounters {
  LinkCounters link;                             // replies, bad CRC, truncated, timeouts...
  std::atomic<std::uint64_t> frames{0};          // new frames delivered
  std::atomic<std::uint64_t> dropped_frames{0};  // gaps in the frame numbers
  std::atomic<std::uint64_t> losses{0};          // times the device was lost
  std::atomic<std::uint64_t> reconnects{0};      // successful bring-ups after a loss
  std::atomic<std::uint64_t> bring_up_failures{0};
};

// Timing knobs; the defaults suit real devices, tests shorten them.
struct NdiTrackerTiming {
  double command_timeout_s = 1.0;  // setup commands (PINIT of a wired tool takes ~2 s: longer)
  double poll_timeout_s = 0.5;     // one BX/TX reply
  double reset_timeout_s = 3.0;    // RESET after a break
  double tcp_connect_timeout_s = 1.0;
  double backoff_initial_s = 0.1;  // first retry after a loss
  double backoff_max_s = 2.0;
  int loss_timeouts = 3;  // polls in a row without a usable reply = device lost
};

class NdiTracker {
 public:
  // Loads every tool's .rom (throws ndi::ToolDefinitionError naming the file), or builds one
  // from its JSON geometry (ndi/rom_writer.h). A JSON geometry that cannot be read, is not
  // usable or does not fit a .rom, and a tool with neither, throw std::invalid_argument naming
  // the tool and the reason.
  static std::vector<NdiToolDefinition> LoadTools(const std::vector<ToolConfig>& tools);

  // The tools of `set` attached to the device named `device`.
  static std::vector<NdiToolDefinition> ToolsFromConfig(const DeviceSetConfig& set,
                                                        const std::string& device);

  // Throws std::invalid_argument when the config has no transport settings or no tools.
  NdiTracker(NdiDeviceConfig config, std::vector<NdiToolDefinition> tools,
             NdiFrameCallback callback, NdiTrackerTiming timing = {});
  ~NdiTracker();
  NdiTracker(const NdiTracker&) = delete;
  NdiTracker& operator=(const NdiTracker&) = delete;

  void Start();
  void Stop();

  // True while the device is up and tracking.
  bool tracking() const { return tracking_; }
  const NdiTrackerCounters& counters() const { return counters_; }

  // The measurement rate polled at: Vicra 20 Hz, Spectra and Vega 60 Hz.
  static double FrameRateHz(NdiModel model);

 private:
  void Run();
  std::unique_ptr<NdiConnection> Open();
  void BringUp(NdiConnection& link);
  void Initialize(NdiConnection& link);
  void LoadToolDefinitions(NdiConnection& link);
  void TrackUntilLost(NdiConnection& link);
  enum class PollOutcome { kReply, kDropped, kNoReply };
  PollOutcome PollOnce(NdiConnection& link, FrameClock& clock);
  void Deliver(const ndi::TrackingReply& reply, double receive_s, FrameClock& clock);
  void DeliverAllMissing(double now_s);
  void Shutdown(NdiConnection& link);
  bool WaitOrStop(double seconds);  // false when Stop was called

  NdiDeviceConfig config_;
  std::vector<NdiToolDefinition> tools_;
  NdiFrameCallback callback_;
  NdiTrackerTiming timing_;
  std::vector<std::uint8_t> handles_;  // the port handle of tools_[i], 0 when not loaded
  SerialPort* serial_ = nullptr;       // the open link's port when on serial (for COMM, break)

  NdiTrackerCounters counters_;
  std::atomic<bool> tracking_{false};
  std::atomic<bool> stop_{false};
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  std::thread thread_;

  // Frame bookkeeping of the tracking loop.
  std::uint32_t last_frame_ = 0;
  bool have_last_frame_ = false;
  std::uint32_t frame_step_ = 0;  // smallest positive frame-number increment seen
};

}  // namespace ostnav::server
