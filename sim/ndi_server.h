#pragma once
// Serves the simulated tracker (sim/ndi_device.h) over a pseudo-terminal or a TCP listener, one
// client at a time, on its own thread: reads command lines ending in CR, answers each in ONE
// write, survives garbage bytes (a line over 1024 bytes without CR is answered ERROR02 and
// dropped), client disconnects and reconnects. Applies the scenario's stall and close faults,
// and writes the ground truth (sim/ground_truth.h) when asked to.
//
//   NdiServer server(DefaultScenario(), NdiServerOptions{});   // a pty
//   driver.Open(server.address());                             // "/dev/pts/5"
//
//   NdiServerOptions tcp;  tcp.transport = NdiTransport::kTcp;  tcp.port = 0;  // a free port
//   NdiServer server2(DefaultScenario(), tcp);   // server2.port(), "127.0.0.1:<port>"

#include "core/byte_stream.h"
#include "sim/ndi_device.h"
#include "sim/scenario.h"

#include <atomic>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace ostnav::sim {

enum class NdiTransport { kPty, kTcp };

struct NdiServerOptions {
  NdiTransport transport = NdiTransport::kPty;
  std::string host = "127.0.0.1";                   // TCP only
  int port = 8765;                                  // TCP only; 0 picks a free port
  std::optional<std::filesystem::path> truth_path;  // ground truth .igs.mha, flushed each second
};

class NdiServer {
 public:
  // Opens the transport and starts serving at once (scenario time 0 is now). Throws IoError if
  // the pty cannot be made or the port cannot be bound.
  NdiServer(Scenario scenario, const NdiServerOptions& options);
  // Stops the thread, closes the transport, flushes the ground truth.
  ~NdiServer();
  NdiServer(const NdiServer&) = delete;
  NdiServer& operator=(const NdiServer&) = delete;

  void Stop();

  // The pty slave path ("/dev/pts/5") or "HOST:PORT".
  std::string address() const;
  int port() const;  // the TCP port actually bound (0 for a pty)
  // The baud rate the client set on the pty slave (-1 for TCP).
  int SlaveBaud() const;

  // Seconds since the server started (the device's scenario time).
  double ScenarioTime() const;
  // Scenario time 0 on the process clock (core/clock.h), for the simulated cameras
  // (sim/camera_stream.h) to expose their frames on the same clock.
  double StartSeconds() const { return start_s_; }

  // Counters (thread-safe).
  int clients_accepted() const { return clients_; }
  int commands_handled() const { return commands_; }
  int corrupted_replies() const { return corrupted_; }
  // The device's COMM settings and mode, read under the server's lock.
  CommSettings comm() const;
  NdiMode mode() const;
  int selected_volume() const;   // the device's measurement volume (SET or VSEL), 1 by default
  int volumes_selected() const;  // SET/VSEL of a volume the device accepted

 private:
  void Serve();
  void ServeClient(ByteStream& stream);
  bool InClosedInterval(double t) const;
  void RecordTruth(double t);

  Scenario scenario_;
  NdiServerOptions options_;
  double start_s_ = 0;
  mutable std::mutex mutex_;  // guards device_ and truth_
  std::unique_ptr<NdiDevice> device_;
  struct Transport;
  std::unique_ptr<Transport> transport_;
  struct Truth;
  std::unique_ptr<Truth> truth_;
  std::atomic<bool> stop_{false};
  std::atomic<int> clients_{0};
  std::atomic<int> commands_{0};
  std::atomic<int> corrupted_{0};
  bool stalled_ = false;
  std::thread thread_;
};

}  // namespace ostnav::sim
