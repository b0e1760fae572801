#include "tests/support/live_processes.h"

#include <sys/wait.h>
#include <unistd.h>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>

namespace ostnav::test {

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

void WriteFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream file(path);
  file << text;
}

std::string BinaryDir() {
  return std::string(OSTNAV_BINARY_DIR) + "/bin/";
}

ProgramOutcome RunProgram(const std::string& command, const std::filesystem::path& output_stem,
                          int timeout_s) {
  const std::string out = output_stem.string() + ".out", err = output_stem.string() + ".err";
  // Built with += only: GCC 12 -O3 warns falsely (-Wrestrict) on chains of + here.
  std::string line = "timeout ";
  line += std::to_string(timeout_s);
  line += ' ';
  line += BinaryDir();
  line += command;
  line += " > ";
  line += out;
  line += " 2> ";
  line += err;
  line += " < /dev/null";
  const int status = std::system(line.c_str());
  ProgramOutcome outcome;
  outcome.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  outcome.out = ReadFile(out);
  outcome.err = ReadFile(err);
  return outcome;
}

bool ServerProcess::Start(const std::filesystem::path& config, const std::filesystem::path& dir,
                          double wait_s) {
  Stop();
  dir_ = dir;
  const std::filesystem::path out = dir / "server.out", err = dir / "server.err";
  pid_ = ::fork();
  if (pid_ < 0) return false;
  if (pid_ == 0) {
    const std::string program = BinaryDir() + "ostnav-server";
    const std::string config_text = config.string();
    if (std::freopen(out.c_str(), "w", stdout) == nullptr ||
        std::freopen(err.c_str(), "w", stderr) == nullptr) {
      std::_Exit(126);
    }
    ::execl(program.c_str(), program.c_str(), "--config", config_text.c_str(), "--port", "0",
            static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  // "ostnav-server: OpenIGTLink on 127.0.0.1:PORT" once it serves.
  const std::string marker = "OpenIGTLink on 127.0.0.1:";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  while (std::chrono::steady_clock::now() < deadline) {
    const std::string text = ReadFile(out);
    const std::size_t at = text.find(marker);
    if (at != std::string::npos && text.find('\n', at) != std::string::npos) {
      port_ = std::stoi(text.substr(at + marker.size()));
      return port_ > 0;
    }
    if (::waitpid(pid_, nullptr, WNOHANG) == pid_) {  // it ended (a refused config)
      pid_ = -1;
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

void ServerProcess::Stop() {
  port_ = 0;
  if (pid_ <= 0) return;
  ::kill(pid_, SIGTERM);
  for (int i = 0; i < 100; ++i) {  // up to 5 s
    if (::waitpid(pid_, nullptr, WNOHANG) == pid_) {
      pid_ = -1;
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ::kill(pid_, SIGKILL);
  ::waitpid(pid_, nullptr, 0);
  pid_ = -1;
}

std::string ServerProcess::Log() const {
  return ReadFile(dir_ / "server.out") + ReadFile(dir_ / "server.err");
}

}  // namespace ostnav::test
