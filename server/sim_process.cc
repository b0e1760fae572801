#include "server/sim_process.h"

#include "core/clock.h"
#include "core/logging.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>

namespace ostnav::server {
namespace {

std::string ExitText(int status) {
  if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "was killed by signal " + std::to_string(WTERMSIG(status));
  return "stopped";
}

}  // namespace

std::filesystem::path SimProcess::BesideThisProgram(const std::string& name) {
  std::error_code error;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) throw SimProcessError("cannot read /proc/self/exe: " + error.message());
  return self.parent_path() / name;
}

SimProcess::SimProcess(std::vector<std::string> arguments, SimProcessOptions options)
    : options_(std::move(options)) {
  const std::filesystem::path program =
      options_.executable.empty() ? BesideThisProgram("ostnav-sim") : options_.executable;
  if (::access(program.c_str(), X_OK) != 0) {
    throw SimProcessError("cannot run the simulator " + program.string() + ": " +
                          std::strerror(errno) + " (build the ostnav-sim target)");
  }
  // Everything the child needs is prepared before fork: after it, only async-signal-safe calls.
  std::vector<std::string> words = {program.string(), "ndi"};
  words.insert(words.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (std::string& word : words) argv.push_back(word.data());
  argv.push_back(nullptr);

  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) {
    throw SimProcessError(std::string("cannot make a pipe for the simulator: ") +
                          std::strerror(errno));
  }
  const pid_t parent = ::getpid();
  pid_ = ::fork();
  if (pid_ < 0) {
    ::close(pipe_fds[0]);
    ::close(pipe_fds[1]);
    throw SimProcessError(std::string("cannot fork the simulator: ") + std::strerror(errno));
  }
  if (pid_ == 0) {
    // The child: stdout into the pipe, no other inherited descriptor (the server's listening
    // sockets stay the server's), default signals, and SIGTERM when the parent goes away.
    ::dup2(pipe_fds[1], STDOUT_FILENO);
    ::close_range(3, ~0U, 0);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    struct sigaction default_action {};
    default_action.sa_handler = SIG_DFL;
    for (int signal_number : {SIGINT, SIGTERM, SIGPIPE}) {
      ::sigaction(signal_number, &default_action, nullptr);
    }
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(126);  // the parent died before prctl
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::close(pipe_fds[1]);
  stdout_fd_ = pipe_fds[0];

  // The first line of stdout says where the simulator serves.
  std::string received;
  const double deadline = NowSeconds() + options_.start_timeout_s;
  std::string problem;
  while (true) {
    const std::size_t newline = received.find('\n');
    if (newline != std::string::npos) {
      address_ = received.substr(0, newline);
      break;
    }
    const double left_s = deadline - NowSeconds();
    if (left_s <= 0) {
      problem = "printed no address within " + std::to_string(options_.start_timeout_s) + " s";
      break;
    }
    pollfd fd{stdout_fd_, POLLIN, 0};
    const int ready = ::poll(&fd, 1, static_cast<int>(left_s * 1000) + 1);
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) continue;
    char buffer[256];
    const ssize_t n = ::read(stdout_fd_, buffer, sizeof(buffer));
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n <= 0) {
      problem = WaitForExit(1.0) ? ExitText(exit_status_) + " before it served"
                                 : "closed its stdout before it served";
      break;
    }
    received.append(buffer, static_cast<std::size_t>(n));
  }
  if (!problem.empty()) {
    Stop();
    throw SimProcessError("the simulator " + program.string() + " " + problem +
                          " (its log is above)");
  }
  OSTNAV_LOG_INFO("simulator started (pid " << pid_ << "), serving on " << address_);
}

SimProcess::~SimProcess() {
  Stop();
}

bool SimProcess::WaitForExit(double timeout_s) {
  if (pid_ <= 0) return true;
  const double deadline = NowSeconds() + timeout_s;
  while (true) {
    int status = 0;
    const pid_t done = ::waitpid(pid_, &status, WNOHANG);
    if (done == pid_ || (done < 0 && errno == ECHILD)) {
      exit_status_ = status;
      pid_ = -1;
      return true;
    }
    if (NowSeconds() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

bool SimProcess::Running() {
  return !WaitForExit(0);
}

void SimProcess::Stop() {
  if (pid_ > 0) {
    const pid_t pid = pid_;
    ::kill(pid, SIGTERM);
    if (!WaitForExit(options_.stop_grace_s)) {
      OSTNAV_LOG_WARNING("simulator (pid " << pid << ") did not stop on SIGTERM within "
                                           << options_.stop_grace_s << " s: SIGKILL");
      ::kill(pid, SIGKILL);
      WaitForExit(5.0);
    } else {
      OSTNAV_LOG_INFO("simulator (pid " << pid << ") " << ExitText(exit_status_));
    }
  }
  if (stdout_fd_ >= 0) {
    ::close(stdout_fd_);
    stdout_fd_ = -1;
  }
}

}  // namespace ostnav::server
