#pragma once
// The simulated Polaris/Vega: a command engine that takes command lines as a client sends them
// and returns the reply bytes exactly as the device would (shared/ref/ndi-combined-api.md
// sections 1, 2, 5, 9). It knows nothing about transports; sim/ndi_server.h carries it over a
// pty or TCP. Time is passed in (seconds of scenario time), so tests are deterministic.
//
// Commands: INIT, RESET, COMM, VER (0-5), APIREV, GETINFO (always ERROR34), GET and SET of
// Param.Tracking.Selected Volume (the only user parameter simulated; others ERROR34), VSEL,
// BEEP, SFLIST 00-02, PHRQ, PVWR, PINIT, PENA, PDIS, PHF, PHSR 00-04, PHINF, TSTART [80], TSTOP,
// TX and BX (reply options 0001, 0800, 1000; 0002/0004/0008 get ERROR33). Every form is accepted
// (NAME:params+CRC, NAME params, bare NAME), case-insensitively. Mode rules as the guide: TX/BX
// and TSTOP only in Tracking, PHRQ/PVWR/PINIT/PENA/PDIS/PHF/PHSR/PHINF/VER/SFLIST/TSTART only in
// Setup (ERROR0C otherwise).
//
// Port handles: allocated by PHRQ (01, 02, ...), occupied after the first PVWR, initialised by
// PINIT (which parses the uploaded .rom: ERROR40 when its signature or checksum is bad), enabled
// by PENA. At PINIT the definition is matched to a scenario tool by part number, else by marker
// geometry; an unmatched definition tracks as MISSING. Only enabled handles are tracked;
// initialised ones that are not enabled are listed as DISABLED, and so is an enabled handle whose
// scenario tool is in a "disabled" interval. INIT and RESET release every handle (a simulator
// choice: the guide does not say) and return to Setup.
//
// Volumes: each model simulates one measurement volume, number 1. SET of the selected volume
// outside 1..1 answers ERROR36 (value out of range), VSEL outside it ERROR24; RESET selects 1.
//
// Frame counter: counts at max(60 Hz, model rate) from construction; RESET and TSTART 80 zero
// it. Measurements happen on the model's rate grid, so a 20 Hz Vicra's frame numbers are 3
// apart. Poses are fitted from noisy markers (sim/marker_measurement.h), deterministic per
// (seed, tool, measurement), with the fit RMS as the error field.

#include "core/rigid_transform.h"
#include "sim/scenario.h"

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ostnav::sim {

enum class NdiMode { kSetup, kTracking };

// What the device knows about one port handle.
struct PortHandle {
  std::vector<std::uint8_t> image;              // the PVWR uploads, as written (up to 1024 bytes)
  bool occupied = false;                        // a PVWR chunk was written
  bool initialized = false;                     // PINIT accepted the definition
  bool enabled = false;                         // PENA
  char priority = 0;                            // S, D or B
  std::optional<ndi::ToolGeometry> definition;  // parsed at PINIT
  std::optional<std::size_t> tool_index;        // the scenario tool it matched, if any
};

// COMM's five digits as received (baud code, data bits, parity, stop bits, handshake).
struct CommSettings {
  int baud = 9600;
  int baud_code = 0;
  int data_bits = 8;
  char parity = 'N';  // N, O, E
  int stop_bits = 1;
  bool handshake = false;
};

class NdiDevice {
 public:
  explicit NdiDevice(Scenario scenario);

  // Handles one command line (with or without its trailing CR) received at scenario time t_s
  // and returns the whole reply: ASCII text + CRC + CR, or BX's binary bytes. Never throws on
  // bad input: it answers ERRORxx as the device does (04 bad CRC, 01 unknown or malformed
  // command, 0C wrong mode, 07/23/08/0D/0E/40 bad parameters, handles or definitions).
  std::string Handle(std::string_view line, double t_s);

  NdiMode mode() const { return mode_; }
  const CommSettings& comm() const { return comm_; }
  int comm_count() const { return comm_count_; }  // COMM commands accepted
  const std::map<std::uint8_t, PortHandle>& handles() const { return handles_; }
  const Scenario& scenario() const { return scenario_; }
  int selected_volume() const { return selected_volume_; }    // by SET or VSEL; 1 by default
  int volumes_selected() const { return volumes_selected_; }  // SET/VSEL of a volume accepted

  // The measurement grid: measurement k happens at scenario time k / rate.
  std::int64_t MeasurementIndexAt(double t_s) const;
  double MeasurementTime(std::int64_t k) const;
  // The frame number the device reports for measurement k (depends on the last counter reset).
  std::uint32_t FrameNumberOf(std::int64_t k) const;

  // Counters for tests and the server's log.
  int commands() const { return commands_; }
  int errors() const { return errors_; }
  int corrupted_replies() const { return corrupted_; }  // bad CRC or truncated by injection

 private:
  std::string Dispatch(const std::string& name, const std::string& params, double t);
  std::string Tracking(bool binary, const std::string& params, double t);
  std::string Phsr(const std::string& params);
  std::string Phinf(const std::string& params);
  std::string Pinit(const std::string& params);
  std::string Pvwr(const std::string& params);
  std::string UserParameter(const std::string& name, const std::string& params);
  void ResetHandles();
  std::string InjectFaults(std::string reply, bool binary);

  Scenario scenario_;
  NdiMode mode_ = NdiMode::kSetup;
  CommSettings comm_;
  int comm_count_ = 0;
  int selected_volume_ = 1;
  int volumes_selected_ = 0;
  std::map<std::uint8_t, PortHandle> handles_;
  double counter_zero_s_ = 0;  // scenario time at which the frame counter was zero
  double counter_rate_hz_ = 60;
  std::uint64_t fault_draws_ = 0;
  int commands_ = 0;
  int errors_ = 0;
  int corrupted_ = 0;
};

}  // namespace ostnav::sim
