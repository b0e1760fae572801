#include "hmd_client/virtual_display.h"

#include "core/logging.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <thread>

namespace ostnav::hmd {
namespace {

constexpr const char* kXvfb = "/usr/bin/Xvfb";

// Waits at most timeout_s for `pid` to exit; true if it did (and was reaped).
bool WaitForExit(int pid, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    const int result = waitpid(pid, nullptr, WNOHANG);
    if (result == pid || (result < 0 && errno == ECHILD)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

void StopProcess(int pid) {
  kill(pid, SIGTERM);
  if (!WaitForExit(pid, 3.0)) {
    kill(pid, SIGKILL);
    WaitForExit(pid, 3.0);
  }
}

}  // namespace

std::unique_ptr<VirtualDisplay> VirtualDisplay::Start(int width, int height, double timeout_s) {
  if (!std::filesystem::exists(kXvfb)) {
    throw VirtualDisplayError("virtual display: /usr/bin/Xvfb is not installed (package xvfb)");
  }
  int fds[2];
  if (pipe(fds) != 0) {
    throw VirtualDisplayError(std::string("virtual display: pipe: ") + std::strerror(errno));
  }
  std::string screen = std::to_string(width);
  screen += 'x';
  screen += std::to_string(height);
  screen += "x24";
  const std::string fd_text = std::to_string(fds[1]);
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    throw VirtualDisplayError(std::string("virtual display: fork: ") + std::strerror(errno));
  }
  if (pid == 0) {
    // Child: Xvfb writes the display number it chose to the pipe once it accepts connections.
    close(fds[0]);
    setpgid(0, 0);  // a terminal's Ctrl-C goes to the client, which then stops Xvfb itself
    const int null_fd = ::open("/dev/null", O_WRONLY);
    if (null_fd >= 0) {
      dup2(null_fd, STDOUT_FILENO);
      dup2(null_fd, STDERR_FILENO);
    }
    execl(kXvfb, "Xvfb", "-displayfd", fd_text.c_str(), "-screen", "0", screen.c_str(), "-nolisten",
          "tcp", "-noreset", static_cast<char*>(nullptr));
    _exit(127);
  }
  close(fds[1]);

  std::string number;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  bool complete = false;
  while (!complete) {
    const double left_s =
        std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (left_s <= 0) break;
    pollfd pfd{fds[0], POLLIN, 0};
    if (poll(&pfd, 1, static_cast<int>(left_s * 1000) + 1) <= 0) continue;
    char buffer[32];
    const ssize_t n = read(fds[0], buffer, sizeof(buffer));
    if (n <= 0) break;  // Xvfb exited without reporting a display
    for (ssize_t i = 0; i < n; ++i) {
      if (buffer[i] == '\n') {
        complete = true;
        break;
      }
      number += buffer[i];
    }
  }
  close(fds[0]);
  if (!complete || number.empty()) {
    StopProcess(pid);
    throw VirtualDisplayError("virtual display: Xvfb did not report a display within " +
                              std::to_string(timeout_s) + " s");
  }
  auto display = std::unique_ptr<VirtualDisplay>(new VirtualDisplay(pid, ":" + number));
  setenv("DISPLAY", display->display_.c_str(), 1);
  OSTNAV_LOG_INFO("virtual display: Xvfb " << display->display_ << " (" << screen << ")");
  return display;
}

std::unique_ptr<VirtualDisplay> VirtualDisplay::StartIfNoDisplay(int width, int height) {
  const char* current = std::getenv("DISPLAY");
  if (current != nullptr && current[0] != '\0') return nullptr;
  return Start(width, height);
}

VirtualDisplay::~VirtualDisplay() {
  StopProcess(pid_);
  unsetenv("DISPLAY");
}

}  // namespace ostnav::hmd
