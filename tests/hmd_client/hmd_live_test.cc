// ostnav-hmd live against ostnav-server, both as the real programs: the server runs the virtual
// operating room (ostnav-sim over a pseudo-terminal) with a static reference and stylus, the
// client renders offscreen and writes its snapshot. The stylus tip is drawn where the true pose
// projects it (within the tracker's noise), and when the server is killed and started again the
// client shows NO CONNECTION, hides the stylus, reconnects by itself and draws it again.

#include "core/clock.h"
#include "hmd_client/eye_projection.h"
#include "igtl/transform_client.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace ostnav::hmd {
namespace {

namespace fs = std::filesystem;

// The static poses of the default scenario (sim/scenario.cc), in degrees as the file wants them.
constexpr const char* kScenario = R"({
  "tracker": { "model": "vicra" },
  "seed": 5,
  "tools": [
    { "name": "Reference", "rom": "8700339.rom",
      "motion": { "type": "static",
                  "pose": { "translation_mm": [-40, -60, -900], "rotation_vector_deg": [0, -90, 0] } } },
    { "name": "Stylus", "rom": "8700340.rom",
      "motion": { "type": "static",
                  "pose": { "translation_mm": [10, 80, -950],
                            "rotation_vector_deg": [11.459156, -80.214091, 5.729578] } } }
  ]
})";

const Eigen::Vector3d kTipInStylus(12.5, -4.0, -158.0);  // configs/calibrations/StylusTipToStylus

Rigid3 StylusToTracker() {
  const double deg = 3.14159265358979323846 / 180.0;
  return FromRotationVector(Eigen::Vector3d(11.459156, -80.214091, 5.729578) * deg,
                            Eigen::Vector3d(10, 80, -950));
}

// The HMD 450 mm above the stylus tip, looking down at it (HMD z along the tracker's -z).
Rigid3 HmdToTracker() {
  const Eigen::Vector3d tip = StylusToTracker() * kTipInStylus;
  Rigid3 hmd = Rigid3::Identity();
  hmd.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  hmd.translation() = tip + Eigen::Vector3d(0, 0, 450);
  return hmd;
}

std::string RowMajorJson(const Rigid3& t) {
  std::string json = "[";
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      json += std::to_string(t.matrix()(r, c));
      if (r != 3 || c != 3) json += ", ";
    }
  }
  return json + "]";
}

EyeIntrinsics Intrinsics() {
  EyeIntrinsics k;
  k.fx = k.fy = 525;
  k.cx = 239.5;
  k.cy = 191.5;
  k.width = 480;
  k.height = 384;
  return k;
}

int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address));
  socklen_t length = sizeof(address);
  getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  close(fd);
  return ntohs(address.sin_port);
}

// A program of bin/ as a child process, its stdout and stderr into a log file.
class Child {
 public:
  Child(const std::string& program, const std::vector<std::string>& arguments,
        const fs::path& log) {
    std::vector<std::string> argv_storage = {program};
    argv_storage.insert(argv_storage.end(), arguments.begin(), arguments.end());
    pid_ = fork();
    if (pid_ == 0) {
      const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      std::vector<char*> argv;
      for (std::string& a : argv_storage) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(program.c_str(), argv.data());
      _exit(127);
    }
  }
  ~Child() { Stop(SIGKILL); }
  // Sends `signal` and waits (at most 10 s, then SIGKILL); returns the exit status or -1.
  int Stop(int signal = SIGTERM) {
    if (pid_ <= 0) return exit_status_;
    kill(pid_, signal);
    int status = 0;
    for (int i = 0; i < 1000; ++i) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        return exit_status_;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return -1;
  }

 private:
  pid_t pid_ = -1;
  int exit_status_ = -1;
};

std::string ReadFile(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Waits (at most timeout_s) until `needle` appears in `log` after position `from`; returns the
// position after it, or npos.
std::size_t WaitForLog(const fs::path& log, const std::string& needle, std::size_t from,
                       double timeout_s) {
  const double end = NowSeconds() + timeout_s;
  while (NowSeconds() < end) {
    const std::string text = ReadFile(log);
    const std::size_t at = from < text.size() ? text.find(needle, from) : std::string::npos;
    if (at != std::string::npos) return at + needle.size();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return std::string::npos;
}

// Centroid of the stylus's yellow pixels (red and green high, blue low) in one eye.
std::optional<Eigen::Vector2d> YellowCentroid(const cv::Mat& eye) {
  double sum = 0, su = 0, sv = 0;
  for (int v = 0; v < eye.rows; ++v) {
    for (int u = 0; u < eye.cols; ++u) {
      const cv::Vec3b p = eye.at<cv::Vec3b>(v, u);
      if (p[2] < 60 || p[1] < 60 || p[0] > 30) continue;
      const double w = p[1];
      sum += w;
      su += w * u;
      sv += w * v;
    }
  }
  if (sum == 0) return std::nullopt;
  return Eigen::Vector2d(su / sum, sv / sum);
}

int RedBannerPixels(const cv::Mat& eye) {
  int red = 0;
  for (int v = 0; v < 10; ++v) {
    for (int u = 0; u < eye.cols; ++u) {
      const cv::Vec3b p = eye.at<cv::Vec3b>(v, u);
      if (p[2] > 150 && p[1] < 60 && p[0] < 60) ++red;
    }
  }
  return red;
}

class HmdLiveTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(OSTNAV_BINARY_DIR) / "hmd_live_test";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    port_ = FreePort();
    std::ofstream(dir_ / "scenario.json") << kScenario;
    const fs::path roms = fs::path(OSTNAV_SHARED_DIR) / "data/plus/NdiToolDefinitions";
    std::ofstream(dir_ / "server.json") << R"({
  "server": { "bind_address": "127.0.0.1", "port": )"
                                        << port_ << R"( },
  "devices": [ { "name": "Polaris", "type": "ndi", "model": "vicra", "transport": "serial",
                 "simulate": ")" << (dir_ / "scenario.json").string()
                                        << R"(" } ],
  "tools": [ { "name": "Reference", "device": "Polaris", "rom": ")"
                                        << (roms / "8700339.rom").string() << R"(" },
             { "name": "Stylus", "device": "Polaris", "rom": ")"
                                        << (roms / "8700340.rom").string() << R"(" } ],
  "calibrations": [")" << OSTNAV_SOURCE_DIR
                                        << R"(/configs/calibrations/StylusTipToStylus.json"],
  "publish": ["ReferenceToTracker", "StylusTipToReference"]
})";
    // The stylus drawn as its tip marker only (a 0.5 mm shaft): its centroid is the tip.
    std::ofstream(dir_ / "scene.json") << R"({
  "server": { "host": "127.0.0.1", "port": )"
                                       << port_ << R"( },
  "eyes": { "width": 480, "height": 384,
            "intrinsics": { "fx": 525, "fy": 525, "cx": 239.5, "cy": 191.5 }, "ipd_mm": 64 },
  "transforms": {
    "live": [ { "name": "ReferenceToTracker", "max_age_s": 0.25 },
              { "name": "StylusTipToReference", "max_age_s": 0.25 } ],
    "static": [ { "name": "ImageToReference",
                  "matrix": [1, 0, 0, 0,  0, 1, 0, 0,  0, 0, 1, 0,  0, 0, 0, 1] },
                { "name": "HMDToTracker", "matrix": )"
                                       << RowMajorJson(HmdToTracker()) << R"( } ]
  },
  "instrument": { "name": "Stylus", "tip_frame": "StylusTip", "length_mm": 0.5, "radius_mm": 2,
                  "colour": [1, 1, 0] },
  "uncertainty": { "show": false }
})";
  }

  std::unique_ptr<Child> StartServer() {
    auto server = std::make_unique<Child>(
        std::string(OSTNAV_BINARY_DIR) + "/bin/ostnav-server",
        std::vector<std::string>{"--config", (dir_ / "server.json").string()}, dir_ / "server.log");
    return server;
  }

  // Waits until the server streams an OK stylus tip (the tracker is up).
  bool WaitUntilStreaming(double timeout_s) {
    igtl::TransformClientOptions options;
    options.port = port_;
    igtl::TransformClient client(options);
    const double end = NowSeconds() + timeout_s;
    std::uint64_t count = 0;
    while (NowSeconds() < end) {
      const auto latest = client.WaitForTransform("StylusTipToReference", count, 0.5);
      if (latest && latest->transform.status == PoseStatus::kOk) return true;
      if (latest) count = latest->count;
    }
    return false;
  }

  // Where the true stylus tip is drawn in the left eye.
  Eigen::Vector2d TrueTipInLeftEye() const {
    const Eigen::Vector3d tip_in_hmd =
        HmdToTracker().inverse() * (StylusToTracker() * kTipInStylus);
    const EyeCamera left = EyeFromIntrinsics(Intrinsics(), Rigid3::Identity(), EyeSide::kLeft, 64);
    return ProjectWithSpaam(ComposeSpaam(left), tip_in_hmd)->pixel;
  }

  fs::path dir_;
  int port_ = 0;
};

TEST_F(HmdLiveTest, StylusDrawnWhereTheTruthProjectsAndRedrawnAfterAServerRestart) {
  std::unique_ptr<Child> server = StartServer();
  ASSERT_TRUE(WaitUntilStreaming(30.0)) << ReadFile(dir_ / "server.log");

  const fs::path log = dir_ / "hmd.log";
  auto hmd = std::make_unique<Child>(
      std::string(OSTNAV_BINARY_DIR) + "/bin/ostnav-hmd",
      std::vector<std::string>{"--config", (dir_ / "scene.json").string(), "--offscreen",
                               "--frames", "100000", "--snapshot", (dir_ / "snapshot").string()},
      log);
  std::size_t at = WaitForLog(log, "hmd: Stylus drawn", 0, 30.0);
  ASSERT_NE(at, std::string::npos) << ReadFile(log);

  // The server goes away: the client says so and hides the stylus (its poses go stale).
  server->Stop(SIGKILL);
  at = WaitForLog(log, "NO CONNECTION to 127.0.0.1:" + std::to_string(port_), at, 10.0);
  ASSERT_NE(at, std::string::npos) << ReadFile(log);
  ASSERT_NE(WaitForLog(log, "hmd: Stylus hidden", at, 10.0), std::string::npos) << ReadFile(log);

  // It comes back on the same port: the client reconnects by itself and draws the stylus again.
  server = StartServer();
  at = WaitForLog(log, "hmd: connected to", at, 30.0);
  ASSERT_NE(at, std::string::npos) << ReadFile(log) << ReadFile(dir_ / "server.log");
  at = WaitForLog(log, "hmd: Stylus drawn", at, 30.0);
  ASSERT_NE(at, std::string::npos) << ReadFile(log);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(hmd->Stop(SIGTERM), 0) << ReadFile(log);
  const std::string text = ReadFile(log);
  std::cout << text.substr(text.rfind("ostnav-hmd: ") == std::string::npos
                               ? 0
                               : text.rfind("ostnav-hmd: ", text.rfind("ostnav-hmd: ") - 1));

  // The last frame (written at exit): connected, no banner, the tip where the truth projects.
  const cv::Mat left = cv::imread((dir_ / "snapshot/left.png").string());
  ASSERT_FALSE(left.empty());
  EXPECT_EQ(RedBannerPixels(left), 0);
  const std::optional<Eigen::Vector2d> drawn = YellowCentroid(left);
  ASSERT_TRUE(drawn);
  const Eigen::Vector2d truth = TrueTipInLeftEye();
  const double error_px = (*drawn - truth).norm();
  // Vicra noise (0.25 mm RMS per marker) moves a tip 158 mm from the stylus markers and the
  // reference by about 0.5 mm, 1.1 mm at worst; at 450 mm, 1 mm is about 1.2 px here.
  std::cout << "measured: stylus tip drawn at " << drawn->transpose() << ", truth projects to "
            << truth.transpose() << ": " << error_px << " px (" << error_px * 450.0 / 525.0
            << " mm at the tip's depth)\n";
  EXPECT_LT(error_px, 3.0);
  server->Stop(SIGTERM);
}

}  // namespace
}  // namespace ostnav::hmd
