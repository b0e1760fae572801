// `make demo` (tools/demo.sh) as CI runs it: with a small DEMO_SECONDS it runs to completion and
// leaves the HMD client's snapshots and the accuracy report where it says; and Ctrl-C (SIGINT to
// its whole process group, as a terminal sends it) in the middle of the live session stops it
// with every program it started: none is left running. The demo's processes are found by a token
// in their environment (children inherit it), so the test sees even grandchildren such as the
// simulator the server starts and the Xvfb the HMD client starts.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;

const std::string kScript = std::string(OSTNAV_SOURCE_DIR) + "/tools/demo.sh";
const std::string kBuild = OSTNAV_BINARY_DIR;

std::string ReadFile(const fs::path& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

// The demo started in its own process group with DEMO_SECONDS, DEMO_STEPS (empty: all) and a
// token in its environment; its stdout and stderr go to `log`.
pid_t StartDemo(int seconds, const std::string& steps, const std::string& token,
                const fs::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setpgid(0, 0);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    const int null = ::open("/dev/null", O_RDONLY);
    ::dup2(null, 0);
    ::setenv("DEMO_SECONDS", std::to_string(seconds).c_str(), 1);
    ::setenv("DEMO_STEPS", steps.c_str(), 1);
    ::setenv("OSTNAV_DEMO_TEST_TOKEN", token.c_str(), 1);
    ::execl("/bin/bash", "bash", kScript.c_str(), kBuild.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::setpgid(pid, pid);  // both sides, so it holds before either runs on
  return pid;
}

// Waits at most timeout_s for the child; its wait status, or -1 on timeout.
int WaitFor(pid_t pid, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return status;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return -1;
}

// Processes (other than this one) whose environment holds the token.
std::vector<int> ProcessesWithToken(const std::string& token) {
  std::string needle = "OSTNAV_DEMO_TEST_TOKEN=";
  needle += token;
  std::vector<int> found;
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator("/proc", error)) {
    const std::string name = entry.path().filename();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    const int pid = std::stoi(name);
    if (pid == ::getpid()) continue;
    const std::string environment = ReadFile(entry.path() / "environ");  // empty if not ours
    std::size_t at = 0;
    while ((at = environment.find(needle, at)) != std::string::npos) {
      const bool starts = at == 0 || environment[at - 1] == '\0';
      const std::size_t end = at + needle.size();
      if (starts && (end == environment.size() || environment[end] == '\0')) {
        found.push_back(pid);
        break;
      }
      at = end;
    }
  }
  return found;
}

// Waits at most timeout_s until no process holds the token; those left then.
std::vector<int> LeftOver(const std::string& token, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  std::vector<int> left = ProcessesWithToken(token);
  while (!left.empty() && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    left = ProcessesWithToken(token);
  }
  return left;
}

std::string Token(const char* what) {
  return std::string(what) + "-" + std::to_string(::getpid());
}

TEST(Demo, RunsToCompletionWithItsSnapshotsAndReport) {
  const fs::path log = fs::temp_directory_path() / (Token("ostnav_demo_run") + ".log");
  const std::string token = Token("run");
  const pid_t demo = StartDemo(3, "", token, log);
  const int status = WaitFor(demo, 100);
  if (status == -1) ::kill(-demo, SIGKILL), ::waitpid(demo, nullptr, 0);
  const std::string output = ReadFile(log);
  ASSERT_NE(status, -1) << "the demo did not finish in 100 s:\n" << output;
  ASSERT_TRUE(WIFEXITED(status)) << output;
  EXPECT_EQ(WEXITSTATUS(status), 0) << output;

  const fs::path out = fs::path(kBuild) / "demo";
  for (const char* snapshot : {"left.png", "right.png", "side_by_side.png"}) {
    EXPECT_GT(
        fs::exists(out / "snapshots" / snapshot) ? fs::file_size(out / "snapshots" / snapshot) : 0,
        1000u)
        << snapshot << "\n"
        << output;
  }
  const nlohmann::json summary = nlohmann::json::parse(ReadFile(out / "verify" / "summary.json"));
  EXPECT_LT(summary["mean_distance_mm"].get<double>(), 0.5);
  EXPECT_TRUE(summary.contains("astm"));
  EXPECT_TRUE(fs::exists(out / "verify" / "report.html"));
  // It says where they are, and the live status line showed the tools with rates and latency.
  EXPECT_NE(output.find("HMD snapshots:"), std::string::npos) << output;
  EXPECT_NE(output.find("accuracy report:"), std::string::npos) << output;
  EXPECT_NE(output.find("StylusTipToReference OK"), std::string::npos) << output;
  EXPECT_NE(output.find("latency"), std::string::npos) << output;
  EXPECT_TRUE(LeftOver(token, 3).empty());
  fs::remove(log);
}

TEST(Demo, CtrlCStopsEverythingItStarted) {
  const fs::path log = fs::temp_directory_path() / (Token("ostnav_demo_int") + ".log");
  const std::string token = Token("int");
  // The live session only, long enough that Ctrl-C comes in its middle.
  const pid_t demo = StartDemo(30, "5", token, log);
  // Wait (at most 60 s) until the live session runs: the server, its simulator, the HMD client.
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  bool in_session = false;
  while (!in_session && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    const std::string output = ReadFile(log);
    in_session = output.find("== 5.") != std::string::npos &&
                 output.find(" s] ", output.find("== 5.")) != std::string::npos;
  }
  const std::vector<int> running = ProcessesWithToken(token);
  std::string names;
  for (int pid : running) names += ReadFile(fs::path("/proc") / std::to_string(pid) / "comm");
  std::cout << "[ measured ] running before Ctrl-C:\n" << names;
  ::kill(-demo, SIGINT);  // what Ctrl-C in a terminal does
  const int status = WaitFor(demo, 20);
  if (status == -1) ::kill(-demo, SIGKILL), ::waitpid(demo, nullptr, 0);
  const std::string output = ReadFile(log);
  ASSERT_TRUE(in_session) << "the live session did not start:\n" << output;
  // The script, the server, its simulator, the HMD client, the status line at least.
  EXPECT_GE(running.size(), 4u) << output;
  ASSERT_NE(status, -1) << "the demo did not stop within 20 s of Ctrl-C:\n" << output;
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 130) << output;
  EXPECT_NE(output.find("interrupted"), std::string::npos) << output;
  const std::vector<int> left = LeftOver(token, 5);
  std::string pids;
  for (int pid : left)
    pids += std::to_string(pid) + " " + ReadFile(fs::path("/proc") / std::to_string(pid) / "comm");
  EXPECT_TRUE(left.empty()) << "left running: " << pids;
  for (int pid : left) ::kill(pid, SIGKILL);
  fs::remove(log);
}

}  // namespace
