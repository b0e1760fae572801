// `ostnav-verify --live` driven by script, no human: a real ostnav-server process on the virtual
// operating room (the simulated Vega it starts itself), the accuracy block 1.55 m in front of it
// with the patient reference beside it, and a stylus that goes round the holes the wizard asks
// for, holding its tip in each for 1.4 s while the shaft rocks (the hands-free landmark rule
// needs the shaft to pivot, so this is a recorded hand path rather than a fixed-orientation
// touch_points motion). The stylus's tip calibration is the truth; the block's registration is
// the truth moved by a known small rigid error, so every hole has a known true error, different
// from hole to hole, which the report must give.
#include "core/rigid_transform.h"
#include "core/sequence_file.h"
#include "core/tcp.h"
#include "core/transform_repository.h"
#include "preop/accuracy_block.h"
#include "verify/live_touches.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace ostnav {
namespace {

namespace fs = std::filesystem;

const std::string kBin = std::string(OSTNAV_BINARY_DIR) + "/bin/";
const std::string kRoms = std::string(OSTNAV_SHARED_DIR) + "/data/plus/NdiToolDefinitions/";
const char* kSecret = "verify live test secret";
constexpr int kHoles = 6;
// The simulated stylus's tip in its marker frame.
const Eigen::Vector3d kTipInStylus(12.5, -4.0, -158.0);
// The reference, static 1.5 m in front of the Vega (as in wizard_live_test.cc).
const Rigid3 kReferenceToTracker = FromRotationVector(Eigen::Vector3d(0, -1.5707963267948966, 0),
                                                      Eigen::Vector3d(-40, -60, -1500));
// The block (its frame is the image frame): its top towards the tracker, turned a little, its
// centre (90, 75, 16) about 1.55 m away.
Rigid3 BlockToTracker() {
  const Rigid3 turn = FromRotationVector(Eigen::Vector3d(0.1, -0.05, 0.3), Eigen::Vector3d::Zero());
  Rigid3 pose = turn;
  pose.translation() = Eigen::Vector3d(10, 20, -1550) - turn.linear() * Eigen::Vector3d(90, 75, 16);
  return pose;
}
// The registration's error, in the block frame: 0.6 degrees about an axis through the block's
// centre and 0.3 mm sideways, so the true error differs from hole to hole (0.3 to 1 mm).
Rigid3 RegistrationError() {
  const Eigen::Vector3d centre(90, 75, 16);
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(0.6 * M_PI / 180, Eigen::Vector3d(1, 2, 0.5).normalized()).matrix();
  Rigid3 error = Rigid3::Identity();
  error.linear() = r;
  error.translation() = centre - r * centre + Eigen::Vector3d(0.3, -0.15, 0.1);
  return error;
}

std::string ReadFile(const fs::path& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

void WriteFile(const fs::path& path, const std::string& text) {
  std::ofstream file(path);
  file << text;
}

std::string Json3(const Eigen::Vector3d& v) {
  std::ostringstream text;
  text.precision(17);
  text << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return text.str();
}

std::string JsonPose(const Rigid3& pose) {
  const Eigen::AngleAxisd angle_axis(pose.linear());
  return "{\"translation_mm\": " + Json3(pose.translation()) + ", \"rotation_vector_deg\": " +
         Json3(angle_axis.axis() * angle_axis.angle() * 180 / M_PI) + "}";
}

// The technician's hand at 100 Hz: slides the tip from hole to hole 10 mm above the block, and
// holds it in each hole while the shaft rocks 12 degrees either way (twice).
class HandPath {
 public:
  void Touch(const Eigen::Vector3d& tip, double dwell_s) {
    for (double t = 0; t < dwell_s; t += kStep) {
      const double rock = 12.0 * M_PI / 180 * std::sin(4 * M_PI * t / dwell_s);
      Add(tip, Eigen::AngleAxisd(rock, Eigen::Vector3d::UnitX()).matrix() * Orientation());
    }
  }
  void Slide(const Eigen::Vector3d& to, double speed_mm_s) {
    const Eigen::Vector3d from = tips_.empty() ? to : tips_.back();
    const Eigen::Vector3d lift = BlockToTracker().linear() * Eigen::Vector3d(0, 0, 10);
    const std::vector<Eigen::Vector3d> path = {from + lift, to + lift, to};
    Eigen::Vector3d at = from;
    for (const Eigen::Vector3d& next : path) {
      const int steps =
          std::max(1, static_cast<int>(std::ceil((next - at).norm() / (speed_mm_s * kStep))));
      for (int s = 1; s <= steps; ++s) {
        const double f = static_cast<double>(s) / steps;
        Add((1 - f) * at + f * next, Orientation());
      }
      at = next;
    }
  }
  void Write(const fs::path& path) const {
    Sequence sequence;
    for (std::size_t i = 0; i < poses_.size(); ++i) {
      SequenceFrame frame;
      frame.timestamp_s = static_cast<double>(i) * kStep;
      frame.frame_number = static_cast<std::int64_t>(i);
      frame.transforms.push_back({"StylusToTracker", poses_[i].matrix(), PoseStatus::kOk});
      sequence.frames.push_back(std::move(frame));
    }
    WriteSequenceFile(path, sequence);
  }

 private:
  static constexpr double kStep = 0.01;
  // The shaft towards the tracker, tilted.
  static Eigen::Matrix3d Orientation() {
    return Eigen::AngleAxisd(0.2, Eigen::Vector3d(1, 1, 0).normalized()).matrix();
  }
  void Add(const Eigen::Vector3d& tip, const Eigen::Matrix3d& rotation) {
    Rigid3 pose = Rigid3::Identity();
    pose.linear() = rotation;
    pose.translation() = tip - rotation * kTipInStylus;
    tips_.push_back(tip);
    poses_.push_back(pose);
  }
  std::vector<Eigen::Vector3d> tips_;
  std::vector<Rigid3> poses_;
};

struct Outcome {
  int exit_code = -1;
  std::string out;
  std::string err;
};

class VerifyLive : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("ostnav_verify_live_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "calibrations");
    WriteFile(dir_ / "secret.txt", std::string(kSecret) + "\n");
    TransformRepository tip;
    Rigid3 tip_to_stylus = Rigid3::Identity();
    tip_to_stylus.translation() = kTipInStylus;
    tip.SetStatic("StylusTipToStylus", tip_to_stylus);
    tip.SaveStatic(dir_ / "calibrations" / "StylusTipToStylus.json", "the truth");
    // The registration the points wizard would have saved, with its known error.
    TransformRepository registration;
    registration.SetStatic("ReferenceToImage",
                           RegistrationError() * BlockToTracker().inverse() * kReferenceToTracker);
    registration.SaveStatic(Path("ReferenceToImage.json"), "the truth moved by a known error");
  }
  void TearDown() override {
    StopServer();
    fs::remove_all(dir_);
  }

  fs::path Path(const std::string& name) const { return dir_ / name; }

  void StartServer(const std::string& stylus_motion) {
    WriteFile(Path("scenario.json"), R"({
  "tracker": {"model": "vega", "frame_rate_hz": 60},
  "seed": 5,
  "tools": [
    {"name": "Reference", "rom": ")" + kRoms +
                                         R"(8700339.rom",
     "motion": {"type": "static", "pose": )" +
                                         JsonPose(kReferenceToTracker) + R"(}},
    {"name": "Stylus", "rom": ")" + kRoms +
                                         R"(8700340.rom", "motion": )" + stylus_motion + R"(}
  ]
})");
    int sim_port = 0;
    {
      TcpListener probe(0);  // a free port for the simulator
      sim_port = probe.port();
    }
    WriteFile(Path("config.json"), R"({
  "server": {"bind_address": "127.0.0.1", "port": 18944, "control_secret": ")" +
                                       std::string(kSecret) + R"("},
  "devices": [{"name": "Tracker", "type": "ndi", "model": "vega", "transport": "tcp",
               "tcp": {"host": "127.0.0.1", "port": )" +
                                       std::to_string(sim_port) + R"(},
               "simulate": "scenario.json"}],
  "tools": [{"name": "Reference", "device": "Tracker", "rom": ")" +
                                       kRoms + R"(8700339.rom"},
            {"name": "Stylus", "device": "Tracker", "rom": ")" +
                                       kRoms + R"(8700340.rom"}],
  "calibrations": ["calibrations/StylusTipToStylus.json"],
  "publish": ["StylusToTracker", "ReferenceToTracker", "StylusTipToReference"],
  "log": {"level": "warning"}
})");
    const fs::path out = Path("server.out");
    server_pid_ = ::fork();
    ASSERT_GE(server_pid_, 0);
    if (server_pid_ == 0) {
      const std::string program = kBin + "ostnav-server";
      const std::string config = Path("config.json").string();
      std::freopen(out.c_str(), "w", stdout);
      std::freopen(Path("server.err").c_str(), "w", stderr);
      // --port 0: a free port (never the fixed ones other tests use).
      ::execl(program.c_str(), program.c_str(), "--config", config.c_str(), "--port", "0",
              static_cast<char*>(nullptr));
      std::_Exit(127);
    }
    const std::string bound = "OpenIGTLink on 127.0.0.1:";
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < deadline && port_ == 0) {
      const std::string text = ReadFile(out);
      const std::size_t at = text.find(bound);
      if (at != std::string::npos && text.find('\n', at) != std::string::npos) {
        port_ = std::stoi(text.substr(at + bound.size()));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ASSERT_GT(port_, 0) << ReadFile(out) << ReadFile(Path("server.err"));
  }

  void StopServer() {
    if (server_pid_ <= 0) return;
    ::kill(server_pid_, SIGTERM);
    for (int i = 0; i < 100; ++i) {  // up to 5 s
      if (::waitpid(server_pid_, nullptr, WNOHANG) == server_pid_) {
        server_pid_ = -1;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ::kill(server_pid_, SIGKILL);
    ::waitpid(server_pid_, nullptr, 0);
    server_pid_ = -1;
  }

  // ostnav-verify --live with `arguments`, bounded by `timeout` (coreutils).
  Outcome Verify(const std::string& arguments) const {
    const std::string out = Path("verify.out").string(), err = Path("verify.err").string();
    const std::string command = "timeout 120 " + kBin + "ostnav-verify --live --secret-file " +
                                Path("secret.txt").string() + " " + arguments + " > " + out +
                                " 2> " + err + " < /dev/null";
    const int status = std::system(command.c_str());
    Outcome o;
    o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    o.out = ReadFile(out);
    o.err = ReadFile(err);
    return o;
  }

  fs::path dir_;
  pid_t server_pid_ = -1;
  int port_ = 0;
};

// The holes the wizard asks for are touched (the hand goes round them three times, so whenever
// the session starts it sees each once); each reported error is the true one within 0.15 mm (a
// landmark averages about a second of 60 Hz poses at the Vega's 0.12 mm marker noise: a few
// hundredths of a millimetre), the mean within 0.08 mm, and the report's files are written.
TEST_F(VerifyLive, ReportsEachTouchedHoleWithItsTrueError) {
  const preop::AccuracyBlock block = preop::DesignAccuracyBlock(1);
  const std::vector<int> plan = verify::PlanLiveHoles(block, kHoles);
  std::map<int, Eigen::Vector3d> hole_in_block;
  for (const preop::BlockHole& hole : block.holes) hole_in_block[hole.id] = hole.position_mm;
  HandPath hand;
  for (int cycle = 0; cycle < 3; ++cycle) {
    for (int id : plan) {
      const Eigen::Vector3d tip = BlockToTracker() * hole_in_block.at(id);
      hand.Slide(tip, 150.0);
      hand.Touch(tip, 1.4);
    }
  }
  hand.Write(Path("touches.igs.mha"));
  StartServer(R"({"type": "recorded", "file": ")" + Path("touches.igs.mha").string() +
              R"(", "transform": "StylusToTracker"})");

  const Outcome o = Verify("--server 127.0.0.1:" + std::to_string(port_) + " --registration " +
                           Path("ReferenceToImage.json").string() + " --holes " +
                           std::to_string(kHoles) + " --out " + Path("report").string() +
                           " --timeout-s 60 --max-mean-distance-mm 1.5 --json");
  ASSERT_EQ(o.exit_code, 0) << o.out << o.err;
  EXPECT_NE(o.err.find("first: hole " + std::to_string(plan.front())), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("running mean"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("next: hole"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("Stylus OK  Reference OK"), std::string::npos) << o.err;

  const nlohmann::json summary = nlohmann::json::parse(o.out);
  ASSERT_EQ(summary["live"]["holes_touched"], kHoles) << o.out;
  EXPECT_TRUE(summary["live"]["untouched"].empty());
  EXPECT_EQ(summary["live"]["far_touches"], 0);
  EXPECT_TRUE(summary["acceptance"]["passed"].get<bool>());
  double sum_true = 0;
  std::map<int, bool> seen;
  for (const nlohmann::json& touch : summary["live"]["touches"]) {
    const int id = touch["hole_id"];
    seen[id] = true;
    const Eigen::Vector3d p = hole_in_block.at(id);
    const double true_mm = (RegistrationError() * p - p).norm();
    const double reported_mm = touch["error_mm"];
    sum_true += true_mm;
    EXPECT_NEAR(reported_mm, true_mm, 0.15) << "hole " << id;
    std::cout << "[ measured ] hole " << id << ": reported " << reported_mm << " mm, true "
              << true_mm << " mm\n";
  }
  EXPECT_EQ(seen.size(), static_cast<std::size_t>(kHoles));
  for (int id : plan) EXPECT_TRUE(seen.count(id)) << "hole " << id;
  EXPECT_NEAR(summary["mean_distance_mm"].get<double>(), sum_true / kHoles, 0.08);
  std::cout << "[ measured ] mean: reported " << summary["mean_distance_mm"].get<double>()
            << " mm, true " << sum_true / kHoles << " mm\n";
  // The same report as --simulate: every hole in holes.csv, the summary, the page.
  EXPECT_TRUE(fs::exists(Path("report/report.html")));
  const nlohmann::json written = nlohmann::json::parse(ReadFile(Path("report/summary.json")));
  EXPECT_NEAR(written["mean_distance_mm"].get<double>(), summary["mean_distance_mm"].get<double>(),
              1e-9);
  const std::string csv = ReadFile(Path("report/holes.csv"));
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), kHoles + 1) << csv;
}

// No server at the address: exit 1, saying which address could not be reached; a registration
// file without ReferenceToImage: exit 2 naming the file, before any connection.
TEST_F(VerifyLive, MissingServerAndWrongRegistrationAreErrors) {
  int free_port = 0;
  {
    TcpListener probe(0);
    free_port = probe.port();
  }
  const Outcome missing = Verify("--server 127.0.0.1:" + std::to_string(free_port) +
                                 " --registration " + Path("ReferenceToImage.json").string() +
                                 " --holes 6 --out " + Path("report").string());
  EXPECT_EQ(missing.exit_code, 1) << missing.out << missing.err;
  EXPECT_NE(
      missing.err.find("cannot connect to ostnav-server at 127.0.0.1:" + std::to_string(free_port)),
      std::string::npos)
      << missing.err;
  EXPECT_FALSE(fs::exists(Path("report/summary.json")));

  const fs::path tip_file = dir_ / "calibrations" / "StylusTipToStylus.json";
  const Outcome wrong =
      Verify("--server 127.0.0.1:" + std::to_string(free_port) + " --registration " +
             tip_file.string() + " --out " + Path("report").string());
  EXPECT_EQ(wrong.exit_code, 2) << wrong.out << wrong.err;
  EXPECT_NE(wrong.err.find(tip_file.string()), std::string::npos) << wrong.err;
  EXPECT_NE(wrong.err.find("ReferenceToImage"), std::string::npos) << wrong.err;
}

}  // namespace
}  // namespace ostnav
