#pragma once
// The virtual operating room as a child process: when an NDI device in the config says
// "simulate", the server starts `ostnav-sim ndi ...` (tools/sim_main.cc) in place of the real
// tracker and talks to it exactly as to a real one, over TCP or a pseudo-terminal. The server
// never links the simulator; it only runs the program found next to its own binary.
//
//   SimProcess sim({"--tcp", "127.0.0.1:8765"});   // waits until the simulator listens
//   sim.address();                                  // "127.0.0.1:8765" (or "/dev/pts/5")
//   sim.Stop();                                     // SIGTERM, then SIGKILL after a grace time
//
// The simulator prints where to connect on the first line of its stdout once it serves (its TCP
// port accepts, or its pty exists); that line is what Start waits for. Its stderr (its log) is
// the server's. The child is also asked to get SIGTERM if the thread that started it dies
// (PR_SET_PDEATHSIG), so a crashed server leaves no simulator holding the port.

#include <sys/types.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace ostnav::server {

class SimProcessError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SimProcessOptions {
  // The ostnav-sim program; empty: "ostnav-sim" in the folder of the running binary.
  std::filesystem::path executable;
  double start_timeout_s = 10.0;  // until the first line of stdout
  double stop_grace_s = 2.0;      // after SIGTERM, before SIGKILL
};

class SimProcess {
 public:
  // Runs `<executable> ndi <arguments...>` and waits for its address line. Throws
  // SimProcessError naming the program and the reason (not found, exited with its code, no
  // address within the timeout: then the child is killed).
  explicit SimProcess(std::vector<std::string> arguments, SimProcessOptions options = {});
  ~SimProcess();  // Stop()
  SimProcess(const SimProcess&) = delete;
  SimProcess& operator=(const SimProcess&) = delete;

  // The simulator's first line: "HOST:PORT" for TCP, the pty slave path for a pty.
  const std::string& address() const { return address_; }
  pid_t pid() const { return pid_; }
  // SIGTERM, wait up to stop_grace_s, then SIGKILL; reaps the child. Safe to call twice.
  void Stop();
  // True until the child has exited (checked without blocking).
  bool Running();

  // `name` in the folder of the running program (/proc/self/exe).
  static std::filesystem::path BesideThisProgram(const std::string& name);

 private:
  // Waits for the child to exit within timeout_s; true (and reaped) if it did.
  bool WaitForExit(double timeout_s);

  SimProcessOptions options_;
  pid_t pid_ = -1;
  int stdout_fd_ = -1;  // kept open until Stop, so the child never writes into a closed pipe
  int exit_status_ = 0;
  std::string address_;
};

}  // namespace ostnav::server
