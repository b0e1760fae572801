#pragma once
// Scaffolding of the tests that run ostnav's programs as real processes: an ostnav-server child
// on a config the test wrote (it starts the simulator itself), and a program run to its end with
// its output captured. For the tests only (tests/support/).
//
//   ServerProcess server;
//   ASSERT_TRUE(server.Start(dir / "config.json", dir)) << server.Log();
//   const ProgramOutcome o = RunProgram("ostnav-calibrate live pivot --server 127.0.0.1:" +
//                                       std::to_string(server.port()) + " ...", dir / "wizard",
//                                       90);
#include <sys/types.h>
#include <filesystem>
#include <string>

namespace ostnav::test {

// The whole file as text ("" if it cannot be read), and a file written with `text`.
std::string ReadFile(const std::filesystem::path& path);
void WriteFile(const std::filesystem::path& path, const std::string& text);

// What a finished program said.
struct ProgramOutcome {
  int exit_code = -1;  // -1: killed by a signal (e.g. by the timeout)
  std::string out;
  std::string err;
};

// Runs `command` (a program in bin/ of the build, then its arguments: a shell command line) with
// stdin from /dev/null, stdout and stderr into `output_stem`.out / .err, killed after `timeout_s`
// seconds (coreutils timeout), and returns what it said.
ProgramOutcome RunProgram(const std::string& command, const std::filesystem::path& output_stem,
                          int timeout_s);

// bin/ of the build under test (OSTNAV_BINARY_DIR/bin/).
std::string BinaryDir();

// ostnav-server as a child process, stopped (SIGTERM, SIGKILL after 5 s) by Stop or the
// destructor.
class ServerProcess {
 public:
  ServerProcess() = default;
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;
  ~ServerProcess() { Stop(); }

  // Starts `bin/ostnav-server --config CONFIG --port 0` with stdout and stderr into
  // DIR/server.out and DIR/server.err, and waits (at most `wait_s`) until it says where it
  // serves OpenIGTLink. False if it did not (Log() says what it printed).
  bool Start(const std::filesystem::path& config, const std::filesystem::path& dir,
             double wait_s = 20);
  void Stop();

  int port() const { return port_; }
  // What the server printed so far (stdout, then stderr).
  std::string Log() const;

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  std::filesystem::path dir_;
};

}  // namespace ostnav::test
