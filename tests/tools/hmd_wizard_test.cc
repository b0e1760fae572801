// The SPAAM eye calibration wizard (ostnav-calibrate hmd, tools/wizards/hmd_wizard.h):
// - simulated (virtual eye + simulated user, through the wizard's own loop): the recovered eyes
//   overlay targets 0.3-0.6 m away within 2 mm; a one-depth session is refused; alignments
//   taken while the tip is MISSING are refused and taken again;
// - the program: offscreen snapshots per alignment, exit codes, a refused run leaves the previous
//   file in force;
// - live: ostnav-calibrate hmd against a real ostnav-server whose simulated Polaris moves the
//   stylus tip to the simulated user's alignment points (hands-free confirmation), which writes
//   the left eye and keeps the file's right eye.
#include "tools/wizards/hmd_wizard.h"

#include "calibration/spaam_eyes.h"
#include "core/refused_input.h"
#include "core/rigid_transform.h"
#include "sim/tracker_model.h"
#include "tests/support/live_processes.h"
#include "tests/support/scenario_json.h"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace ostnav::tools {
namespace {

namespace fs = std::filesystem;

using test::JsonPose;
using test::ReadFile;
using test::RunProgram;

class HmdWizard : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("ostnav_hmd_wizard_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// Overlay error of an estimated eye at points the true eye sees 0.3-0.6 m away over its display:
// where the estimate draws the point, seen by the true eye at the point's depth, against the
// point (mm).
std::vector<double> OverlayErrorsMm(const SpaamMatrix& estimated, const SimulatedEye& truth,
                                    int width, int height) {
  std::vector<double> errors;
  const Eigen::Matrix3d k_inverse = truth.K.inverse();
  for (double depth = 300; depth <= 600; depth += 50) {
    for (int row = 0; row < 5; ++row) {
      for (int col = 0; col < 7; ++col) {
        const Eigen::Vector2d pixel(0.1 * width + 0.8 * width * col / 6.0,
                                    0.1 * height + 0.8 * height * row / 4.0);
        const Eigen::Vector3d in_eye = depth * (k_inverse * pixel.homogeneous());
        const Eigen::Vector3d in_hmd = truth.hmd_to_eye.inverse() * in_eye;
        const Eigen::Vector2d drawn = (estimated * in_hmd.homogeneous()).hnormalized();
        const Eigen::Vector3d seen_in_eye = depth * (k_inverse * drawn.homogeneous());
        errors.push_back((seen_in_eye - in_eye).norm());
      }
    }
  }
  return errors;
}

double Percentile(std::vector<double> values, double fraction) {
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(fraction * (values.size() - 1))];
}

HmdWizardOptions Simulated(const fs::path& out, unsigned seed) {
  HmdWizardOptions o;
  o.headless = true;
  o.out = out;
  o.simulate = HmdWizardSimulation{};
  o.simulate->seed = seed;
  return o;
}

TEST_F(HmdWizard, SimulatedSessionsRecoverBothEyesWithinTwoMillimetresAtArmsLength) {
  // 2 px pointing noise, 20 alignments at 250/400/550 mm (+-10 %), ten users (seeds).
  std::vector<double> all;
  std::vector<double> rms;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    std::ostringstream log;
    const HmdWizardResult result =
        RunHmdWizard(Simulated(dir_ / ("eyes" + std::to_string(seed) + ".json"), seed), log);
    ASSERT_EQ(result.eyes.size(), 2u);
    const SpaamEyes saved = LoadSpaamEyes(result.saved);
    ASSERT_TRUE(saved.left && saved.right);
    for (const auto& [name, entry] :
         {std::pair("left", *saved.left), std::pair("right", *saved.right)}) {
      const std::vector<double> errors =
          OverlayErrorsMm(entry.matrix, SimulatedHmdEye(name, 1280, 720), 1280, 720);
      all.insert(all.end(), errors.begin(), errors.end());
      rms.push_back(entry.rms_px);
      EXPECT_EQ(entry.alignments, 20);
      EXPECT_LT(Percentile(errors, 1.0), 2.0) << name << " eye, seed " << seed;
    }
  }
  std::printf(
      "SPAAM overlay error at 0.3-0.6 m, 2 px pointing noise, 20 alignments, 10 users x 2 eyes "
      "(%zu target points): median %.3f mm, 95%% %.3f mm, max %.3f mm; solve RMS %.2f-%.2f px\n",
      all.size(), Percentile(all, 0.5), Percentile(all, 0.95), Percentile(all, 1.0),
      *std::min_element(rms.begin(), rms.end()), *std::max_element(rms.begin(), rms.end()));
  EXPECT_LT(Percentile(all, 0.95), 1.5);
}

TEST_F(HmdWizard, AOneDepthSessionIsRefusedWithTheReasonAndNothingIsWritten) {
  HmdWizardOptions o = Simulated(dir_ / "eyes.json", 4);
  o.depths_mm = {400.0};
  std::ostringstream log;
  try {
    RunHmdWizard(o, log);
    FAIL() << "a one-depth session was saved";
  } catch (const RefusedInput& e) {
    EXPECT_NE(std::string(e.what()).find("one depth"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir_ / "eyes.json"));
  // Too few crosshairs: refused before anything is shown.
  o.depths_mm = {250.0, 550.0};
  o.alignments = 5;
  EXPECT_THROW(RunHmdWizard(o, log), RefusedInput);
}

TEST_F(HmdWizard, AnAlignmentConfirmedWhileTheTipIsMissingIsRefusedAndTakenAgain) {
  HmdWizardOptions o = Simulated(dir_ / "eyes.json", 5);
  o.eyes = {"left"};
  o.simulate->missing_every = 4;  // targets 4, 8, 12, 16, 20: first confirmation MISSING
  std::ostringstream log;
  const HmdWizardResult result = RunHmdWizard(o, log);
  ASSERT_EQ(result.eyes.size(), 1u);
  EXPECT_EQ(result.eyes[0].refused, 5);
  EXPECT_EQ(result.eyes[0].alignments.size(), 20u);
  const std::string text = log.str();
  EXPECT_NE(text.find("4/20 refused (simulated user): the stylus tip is MISSING; not recorded"),
            std::string::npos)
      << text;
  // None of the refused confirmations made it in: the eye is as good as without them.
  const std::vector<double> errors =
      OverlayErrorsMm(result.eyes[0].result.matrix, SimulatedHmdEye("left", 1280, 720), 1280, 720);
  EXPECT_LT(Percentile(errors, 1.0), 2.0);
}

TEST_F(HmdWizard, AnOutlierAlignmentIsFlaggedAndTakenAgainWithRedoOutliers) {
  HmdWizardOptions o = Simulated(dir_ / "eyes.json", 6);
  o.eyes = {"left"};
  o.simulate->pointing_noise_px = 1.0;
  o.simulate->botched_targets = {9};  // alignment 10 misses its crosshair by 25 px
  std::ostringstream flagged_log;
  const HmdWizardResult flagged = RunHmdWizard(o, flagged_log);
  ASSERT_EQ(flagged.eyes[0].result.outlier.size(), 20u);
  EXPECT_TRUE(flagged.eyes[0].result.outlier[9]) << flagged_log.str();
  EXPECT_NE(flagged_log.str().find("OUTLIER: redo it"), std::string::npos);

  o.redo_outliers = true;
  std::ostringstream redo_log;
  const HmdWizardResult redone = RunHmdWizard(o, redo_log);
  EXPECT_NE(redo_log.str().find("taking the"), std::string::npos) << redo_log.str();
  EXPECT_FALSE(redone.eyes[0].result.outlier[9]) << redo_log.str();
  EXPECT_LT(redone.eyes[0].result.rms_px, flagged.eyes[0].result.rms_px);
  const auto errors = [](const HmdWizardResult& r) {
    return Percentile(
        OverlayErrorsMm(r.eyes[0].result.matrix, SimulatedHmdEye("left", 1280, 720), 1280, 720),
        1.0);
  };
  std::printf("one 25 px outlier in 20: overlay error max %.2f mm kept, %.2f mm after the redo\n",
              errors(flagged), errors(redone));
  EXPECT_LT(errors(redone), 2.0);
}

// ----------------------------------------------------------------------------------------------
// The program, as a process.

TEST_F(HmdWizard, TheProgramSnapshotsEachAlignmentAndARefusedRunLeavesThePreviousFileInForce) {
  const fs::path out = dir_ / "hmd-eyes.json";
  const test::ProgramOutcome first = RunProgram(
      "ostnav-calibrate hmd --simulate --eye both --alignments 8 --width 640 --height 400 "
      "--offscreen --snapshot " +
          (dir_ / "snaps").string() + " --out " + out.string() + " --seed 3",
      dir_ / "first", 120);
  ASSERT_EQ(first.exit_code, 0) << first.out << first.err;
  EXPECT_NE(first.out.find("saved left right eye calibration to " + out.string()),
            std::string::npos)
      << first.out;
  EXPECT_NE(first.out.find("residual (px)"), std::string::npos);
  for (const char* eye : {"left", "right"}) {
    for (int k = 1; k <= 8; ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "%s-%02d.png", eye, k);
      EXPECT_TRUE(fs::exists(dir_ / "snaps" / name)) << name;
    }
  }
  const std::string saved = ReadFile(out);

  // All at one depth: refused (exit 2, the reason on stderr); the file is untouched, no version
  // is added.
  const test::ProgramOutcome refused = RunProgram(
      "ostnav-calibrate hmd --simulate --eye left --alignments 8 --width 640 --height 400 "
      "--headless --depths-mm 400 --out " +
          out.string(),
      dir_ / "refused", 60);
  EXPECT_EQ(refused.exit_code, 2) << refused.out << refused.err;
  EXPECT_NE(refused.err.find("refused: SPAAM: the aligned points are all at about one depth"),
            std::string::npos)
      << refused.err;
  EXPECT_EQ(ReadFile(out), saved);
  EXPECT_FALSE(fs::exists(dir_ / "hmd-eyes.json.1"));

  // A wrong command line: exit 1 with the usage.
  const test::ProgramOutcome usage =
      RunProgram("ostnav-calibrate hmd --eye middle", dir_ / "usage", 30);
  EXPECT_EQ(usage.exit_code, 1);
  EXPECT_NE(usage.err.find("--eye wants left, right or both"), std::string::npos) << usage.err;
}

// ----------------------------------------------------------------------------------------------
// Live: the wizard against ostnav-server, whose simulated Polaris moves the stylus tip to the
// simulated user's alignment points.

int FreePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address);
  socklen_t length = sizeof address;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  ::close(fd);
  return ntohs(address.sin_port);
}

TEST_F(HmdWizard, LiveAgainstARealServerTheHeldTipCalibratesTheLeftEyeAndKeepsTheRightOne) {
  constexpr int kWidth = 1280;
  constexpr int kHeight = 720;
  constexpr int kAlignments = 8;
  const std::vector<double> depths = {250.0, 380.0, 500.0};
  const SimulatedEye truth = SimulatedHmdEye("left", kWidth, kHeight);

  // Where the simulated user holds the tip for each crosshair, in the HMD frame.
  SpaamSessionOptions session_options;
  session_options.width = kWidth;
  session_options.height = kHeight;
  session_options.alignments = kAlignments;
  session_options.suggested_depths_mm = depths;
  SimulatedSpaamUser::Options user_options;
  user_options.pointing_noise_px = 0.5;
  user_options.depth_jitter_fraction = 0.05;
  SimulatedSpaamUser user(truth, user_options, 11);
  std::vector<Eigen::Vector3d> points_in_hmd;
  for (const SpaamTarget& target : SpaamTargets(session_options)) {
    points_in_hmd.push_back(user.Align(target));
  }
  for (std::size_t i = 0; i < points_in_hmd.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      ASSERT_GT((points_in_hmd[i] - points_in_hmd[j]).norm(), 20.0) << i << " " << j;
    }
  }

  // The left eye 1.15 m in front of the Vicra looking at it (eye z = tracker +z): the points are
  // 0.65-0.9 m from the tracker, inside its volume, and so are the HMD and the stylus markers.
  const Rigid3 eye_to_tracker(Eigen::Translation3d(0, 0, -1150));
  const Rigid3 hmd_to_tracker = eye_to_tracker * truth.hmd_to_eye;
  const Eigen::Vector3d tip_in_stylus(12.5, -4.0, -158.0);  // configs/calibrations
  const Eigen::Matrix3d stylus_rotation =
      Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();  // markers away
  const sim::MeasurementVolume volume = sim::VicraModel().volume;
  EXPECT_TRUE(volume.Contains(hmd_to_tracker.translation()));
  std::vector<Eigen::Vector3d> points_in_tracker;
  for (const Eigen::Vector3d& p : points_in_hmd) {
    points_in_tracker.push_back(hmd_to_tracker * p);
    EXPECT_TRUE(volume.Contains(points_in_tracker.back())) << points_in_tracker.back().transpose();
    EXPECT_TRUE(volume.Contains(points_in_tracker.back() - stylus_rotation * tip_in_stylus));
  }

  // The stylus is hidden for the first 6 segments (8.4 s: the server is up and the wizard
  // connected by then), then appears held at the first point, and moves to each next one (0.4 s)
  // and holds it (1.0 s).
  constexpr double kMove = 0.4;
  constexpr double kDwell = 1.0;
  constexpr int kLeadSegments = 6;
  std::string points_json;
  for (int i = 0; i < kLeadSegments; ++i) points_json += test::Json3(points_in_tracker[0]) + ", ";
  for (std::size_t i = 0; i < points_in_tracker.size(); ++i) {
    points_json +=
        test::Json3(points_in_tracker[i]) + (i + 1 < points_in_tracker.size() ? ", " : "");
  }
  const fs::path scenario = dir_ / "scenario.json";
  std::ofstream(scenario) << R"({"tracker": {"model": "vicra", "noise_rms_mm": 0.05}, "seed": 3,
    "tools": [
      {"name": "HMD", "rom": "8700339.rom", "motion": {"type": "static", "pose": )"
                          << JsonPose(hmd_to_tracker) << R"(}},
      {"name": "Stylus", "rom": "8700340.rom",
       "motion": {"type": "touch_points", "points_mm": [)"
                          << points_json << R"(], "tip_mm": )" << test::Json3(tip_in_stylus)
                          << R"(, "pose": )" << JsonPose(Rigid3(stylus_rotation)) << R"(,
                  "move_s": )"
                          << kMove << R"(, "dwell_s": )" << kDwell << R"(},
       "dropouts": [[0, )" << kLeadSegments * (kMove + kDwell)
                          << R"(]]}]})";
  const std::string plus = std::string(OSTNAV_SHARED_DIR) + "/data/plus/NdiToolDefinitions/";
  const fs::path config = dir_ / "server.json";
  const int sim_port = FreePort();
  std::ofstream(config) << R"({
    "server": {"bind_address": "127.0.0.1", "port": 18944, "allow": ["127.0.0.1"]},
    "devices": [{"name": "Polaris", "type": "ndi", "model": "vicra", "transport": "tcp",
                 "tcp": {"host": "127.0.0.1", "port": )"
                        << sim_port << R"(}, "reply_format": "BX", "simulate": ")"
                        << scenario.string() << R"("}],
    "tools": [{"name": "HMD", "device": "Polaris", "rom": ")"
                        << plus << R"(8700339.rom"},
              {"name": "Stylus", "device": "Polaris", "rom": ")"
                        << plus << R"(8700340.rom"}],
    "calibrations": [")" << OSTNAV_SOURCE_DIR
                        << R"(/configs/calibrations/StylusTipToStylus.json"],
    "publish": ["StylusTipToHMD", "StylusToTracker", "HMDToTracker"]})";

  // The file already holds both eyes; the run recalibrates the left one.
  const fs::path out = dir_ / "hmd-eyes.json";
  SpaamEyes previous;
  SpaamCalibration old_left{
      "left", kWidth, kHeight, SimulatedHmdEye("right", kWidth, kHeight).Matrix(), 3.0, 20};
  SpaamCalibration old_right{
      "right", kWidth, kHeight, SimulatedHmdEye("right", kWidth, kHeight).Matrix(), 1.5, 20};
  previous.Set(old_left);
  previous.Set(old_right);
  SaveSpaamEyes(out, previous);
  const std::string previous_text = ReadFile(out);

  // The server first (its simulator starts the scenario clock: the stylus stays hidden for the
  // lead-in), then the wizard, run to its end; it gives up by itself after 60 s.
  test::ServerProcess server;
  ASSERT_TRUE(server.Start(config, dir_)) << server.Log();
  const test::ProgramOutcome wizard = RunProgram(
      "ostnav-calibrate hmd --server 127.0.0.1:" + std::to_string(server.port()) +
          " --eye left --alignments " + std::to_string(kAlignments) +
          " --depths-mm 250,380,500 --hold-s 0.5 --headless --timeout-s 60 --out " + out.string(),
      dir_ / "wizard", 90);
  server.Stop();
  const std::string& wizard_out = wizard.out;
  ASSERT_EQ(wizard.exit_code, 0) << wizard_out << wizard.err << server.Log();
  EXPECT_NE(wizard_out.find("8/8 taken (held still 0.5 s)"), std::string::npos) << wizard_out;

  const SpaamEyes saved = LoadSpaamEyes(out);
  ASSERT_TRUE(saved.left && saved.right);
  EXPECT_EQ(saved.right->matrix, old_right.matrix);  // the right eye is kept
  EXPECT_EQ(saved.left->alignments, kAlignments);
  EXPECT_EQ(ReadFile(dir_ / "hmd-eyes.json.1"), previous_text);  // the previous version kept
  const std::vector<double> errors = OverlayErrorsMm(saved.left->matrix, truth, kWidth, kHeight);
  std::printf(
      "live SPAAM (8 hands-free alignments through ostnav-server, Vicra noise 0.05 mm): "
      "RMS %.2f px, overlay error at 0.3-0.6 m median %.2f mm, max %.2f mm\n",
      saved.left->rms_px, Percentile(errors, 0.5), Percentile(errors, 1.0));
  EXPECT_LT(saved.left->rms_px, 5.0);
  EXPECT_LT(Percentile(errors, 1.0), 5.0);
}

}  // namespace
}  // namespace ostnav::tools
