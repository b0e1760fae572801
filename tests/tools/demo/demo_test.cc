// `make demo` (tools/demo.sh) as CI runs it. With a small DEMO_SECONDS it runs to completion (every
// step but the hybrid room, step 4, which only prints the status of a server on
// configs/demo-hybrid.json: step 1 checks that file, and tests/server/hybrid_room_test.cc runs and
// checks its devices and fusion; leaving it out saves 6 s of CI): the
// scripted session's live wizards (pivot, axis, fiducials, surface) are accepted and their results
// are accurate against the scenario's truth (configs/sim/demo-session.json: the stylus tip, the
// patient reference; the phantom where configs/demo-scene.json's ImageToReference puts it), the
// HMD client's snapshot shows the stylus at the plan's target, and the accuracy report is there.
// And Ctrl-C (SIGINT to its whole process group, as a terminal sends it) in the middle of a live
// wizard stops it with every program it started: none is left running. The demo's processes are
// found by a token in their environment (children inherit it), so the test sees even
// grandchildren such as the simulator the server starts and the Xvfb the HMD client starts.
#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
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
using Rigid = Eigen::Isometry3d;

const std::string kSource = OSTNAV_SOURCE_DIR;
const std::string kScript = kSource + "/tools/demo.sh";
const std::string kBuild = OSTNAV_BINARY_DIR;

std::string ReadFile(const fs::path& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

nlohmann::json ReadJson(const fs::path& path) {
  return nlohmann::json::parse(ReadFile(path));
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

Eigen::Vector3d Vector(const nlohmann::json& xyz) {
  return {xyz.at(0).get<double>(), xyz.at(1).get<double>(), xyz.at(2).get<double>()};
}

// A row-major 4x4 (16 numbers) as a rigid transform.
Rigid FromRowMajor(const nlohmann::json& values) {
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = values.at(static_cast<std::size_t>(4 * r + c));
  }
  Rigid pose = Rigid::Identity();
  pose.linear() = m.topLeftCorner<3, 3>();
  pose.translation() = m.topRightCorner<3, 1>();
  return pose;
}

// A scenario pose {"translation_mm", "rotation_vector_deg"}.
Rigid FromScenarioPose(const nlohmann::json& pose) {
  const Eigen::Vector3d rotation = Vector(pose.at("rotation_vector_deg")) * M_PI / 180;
  Rigid out = Rigid::Identity();
  if (rotation.norm() > 0)
    out.linear() = Eigen::AngleAxisd(rotation.norm(), rotation.normalized()).matrix();
  out.translation() = Vector(pose.at("translation_mm"));
  return out;
}

// `name` from a calibration file the server saved (core/transform_repository.h's format).
Rigid Saved(const fs::path& file, const std::string& name) {
  const nlohmann::json saved = ReadJson(file);
  for (const nlohmann::json& transform : saved.at("transforms")) {
    if (transform.at("name") == name) return FromRowMajor(transform.at("matrix"));
  }
  ADD_FAILURE() << file << " holds no " << name;
  return Rigid::Identity();
}

// The session's truth: the scenario's stylus tip and patient reference, and the phantom's image
// frame where the demo scene's stored registration puts it (the scenario was built from it).
struct Truth {
  Eigen::Vector3d tip_in_stylus;
  Rigid reference_to_tracker;
  Rigid image_to_reference;
  Eigen::Vector3d target_in_image;
};

Truth ReadTruth() {
  const nlohmann::json scenario = ReadJson(kSource + "/configs/sim/demo-session.json");
  const nlohmann::json scene = ReadJson(kSource + "/configs/demo-scene.json");
  Truth truth;
  for (const nlohmann::json& tool : scenario.at("tools")) {
    if (tool.at("name") == "Reference") {
      truth.reference_to_tracker = FromScenarioPose(tool.at("motion").at("pose"));
    } else {
      // The first phase is the pivot about the divot.
      truth.tip_in_stylus = Vector(tool.at("motion").at("phases").at(0).at("motion").at("tip_mm"));
    }
  }
  for (const nlohmann::json& fixed : scene.at("transforms").at("static")) {
    if (fixed.at("name") == "ImageToReference") {
      truth.image_to_reference = FromRowMajor(fixed.at("matrix"));
    }
  }
  truth.target_in_image = Vector(scene.at("plan").at("target"));
  return truth;
}

// Where the plan's target is in the left eye's snapshot (pixels, top-left origin): the demo
// scene's uncalibrated eyes (intrinsics, the left eye ipd/2 to the left of the HMD frame) and its
// fixed HMDToTracker, with the true ImageToTracker.
Eigen::Vector2d TargetInLeftEye(const Truth& truth) {
  const nlohmann::json scene = ReadJson(kSource + "/configs/demo-scene.json");
  Rigid hmd_to_tracker = Rigid::Identity();
  for (const nlohmann::json& fixed : scene.at("transforms").at("static")) {
    if (fixed.at("name") == "HMDToTracker") hmd_to_tracker = FromRowMajor(fixed.at("matrix"));
  }
  const nlohmann::json& eyes = scene.at("eyes");
  const Eigen::Vector3d in_hmd = hmd_to_tracker.inverse() * truth.reference_to_tracker *
                                 truth.image_to_reference * truth.target_in_image;
  const Eigen::Vector3d in_left_eye =
      in_hmd + Eigen::Vector3d(eyes.at("ipd_mm").get<double>() / 2, 0, 0);
  const nlohmann::json& k = eyes.at("intrinsics");
  return {k.at("fx").get<double>() * in_left_eye.x() / in_left_eye.z() + k.at("cx").get<double>(),
          k.at("fy").get<double>() * in_left_eye.y() / in_left_eye.z() + k.at("cy").get<double>()};
}

// The instrument's colour (configs/demo-scene.json: yellow), dimmed under the translucent skin:
// green near red, little blue (the skin is (118, 93, 69), the target marker magenta).
bool Yellowish(const cv::Vec3b& bgr) {
  const double blue = bgr[0], green = bgr[1], red = bgr[2];
  return red > 90 && green > 0.8 * red && blue < 0.5 * green;
}

TEST(Demo, RunsToCompletionCalibratingLiveAndNavigatingToTheTarget) {
  const fs::path log = fs::temp_directory_path() / (Token("ostnav_demo_run") + ".log");
  const std::string token = Token("run");
  const pid_t demo = StartDemo(3, "1,2,3,5", token, log);
  const int status = WaitFor(demo, 140);
  if (status == -1) ::kill(-demo, SIGKILL), ::waitpid(demo, nullptr, 0);
  const std::string output = ReadFile(log);
  ASSERT_NE(status, -1) << "the demo did not finish in 140 s:\n" << output;
  ASSERT_TRUE(WIFEXITED(status)) << output;
  EXPECT_EQ(WEXITSTATUS(status), 0) << output;

  // Each live wizard accepted its result and the server saved it as a new version.
  for (const char* saved :
       {"saved StylusTipToStylus version 2", "saved StylusTipToStylus version 3",
        "saved ReferenceToImage version 1", "saved ReferenceToImage version 2"}) {
    EXPECT_NE(output.find(saved), std::string::npos) << saved << "\n" << output;
  }
  const Truth truth = ReadTruth();
  const fs::path out = fs::path(kBuild) / "demo";
  const fs::path calibrations = out / "session" / "calibrations";
  // The tip: the pivot's version (kept as .2 when the axis saved version 3) and the one in force.
  const Eigen::Vector3d pivot_tip =
      Saved(calibrations / "StylusTipToStylus.json.2", "StylusTipToStylus").translation();
  const Rigid tip_to_stylus = Saved(calibrations / "StylusTipToStylus.json", "StylusTipToStylus");
  std::cout << "[ measured ] pivot tip error " << (pivot_tip - truth.tip_in_stylus).norm()
            << " mm, in force " << (tip_to_stylus.translation() - truth.tip_in_stylus).norm()
            << " mm\n";
  EXPECT_LT((pivot_tip - truth.tip_in_stylus).norm(), 0.3) << pivot_tip.transpose();
  EXPECT_LT((tip_to_stylus.translation() - truth.tip_in_stylus).norm(), 0.3);
  // The axis: the tip frame's -Z along the shaft (the scenario spins about the tip-origin line).
  const Eigen::Vector3d shaft = -tip_to_stylus.linear().col(2);
  const double axis_error_deg =
      std::acos(std::clamp(shaft.dot(-truth.tip_in_stylus.normalized()), -1.0, 1.0)) * 180 / M_PI;
  std::cout << "[ measured ] axis error " << axis_error_deg << " deg\n";
  EXPECT_LT(axis_error_deg, 1.0);

  // The registration at the plan's target: the points version (.1) and the surface one in force.
  const Eigen::Vector3d target_in_reference = truth.image_to_reference * truth.target_in_image;
  auto error_at_target = [&](const Rigid& reference_to_image) {
    return (reference_to_image * target_in_reference - truth.target_in_image).norm();
  };
  const double points_mm =
      error_at_target(Saved(calibrations / "ReferenceToImage.json.1", "ReferenceToImage"));
  const double surface_mm =
      error_at_target(Saved(calibrations / "ReferenceToImage.json", "ReferenceToImage"));
  std::cout << "[ measured ] registration error at the target: fiducials " << points_mm
            << " mm, fiducials and surface " << surface_mm << " mm\n";
  EXPECT_LT(points_mm, 1.0);
  EXPECT_LT(surface_mm, 1.0);

  // The snapshots, and the stylus drawn at the target: the instrument's colour within 12 px of
  // where the target projects in the left eye (the stylus comes down the trajectory towards the
  // viewer, so it covers the target's pixel).
  for (const char* snapshot : {"left.png", "right.png", "side_by_side.png"}) {
    EXPECT_GT(
        fs::exists(out / "snapshots" / snapshot) ? fs::file_size(out / "snapshots" / snapshot) : 0,
        1000u)
        << snapshot << "\n"
        << output;
  }
  const cv::Mat left = cv::imread((out / "snapshots" / "left.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(left.empty());
  const Eigen::Vector2d target_px = TargetInLeftEye(truth);
  int yellow = 0;
  for (int v = static_cast<int>(target_px.y()) - 12; v <= static_cast<int>(target_px.y()) + 12;
       ++v) {
    for (int u = static_cast<int>(target_px.x()) - 12; u <= static_cast<int>(target_px.x()) + 12;
         ++u) {
      if (u >= 0 && v >= 0 && u < left.cols && v < left.rows && Yellowish(left.at<cv::Vec3b>(v, u)))
        ++yellow;
    }
  }
  std::cout << "[ measured ] target at (" << target_px.x() << ", " << target_px.y()
            << ") px in the left eye: " << yellow << " of 625 pixels around it are the stylus's\n";
  EXPECT_GT(yellow, 20) << "the stylus is not drawn at the target";

  // The accuracy report, and the demo says where everything is; the live status line showed the
  // tools with rates and latency.
  const nlohmann::json summary = ReadJson(out / "verify" / "summary.json");
  EXPECT_LT(summary["mean_distance_mm"].get<double>(), 0.5);
  EXPECT_TRUE(summary.contains("astm"));
  EXPECT_TRUE(fs::exists(out / "verify" / "report.html"));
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
  // The scripted session only; Ctrl-C comes while the pivot wizard captures.
  const pid_t demo = StartDemo(30, "3", token, log);
  // Wait (at most 60 s) until the wizard runs against the server and its simulator.
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  bool in_session = false;
  while (!in_session && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    const std::string output = ReadFile(log);
    in_session = output.find("== 3a.") != std::string::npos &&
                 output.find("pivot poses [", output.find("== 3a.")) != std::string::npos;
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
  // The script, the server, its simulator and the wizard at least.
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
