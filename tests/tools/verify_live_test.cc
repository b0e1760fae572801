// `ostnav-verify --live` driven by script, no human: a real ostnav-server process on the virtual
// operating room (the simulated Vega, ostnav-sim, that it starts itself), the accuracy block
// 1.55 m in front of it with the patient reference beside it, and a stylus that goes round the
// holes of the plan in the order the wizard asks for them (the simulator's touch_tour motion,
// sim/touch_tour.h): into each target hole, where the tip stays while the shaft rocks (the
// hands-free landmark rule), then into each through hole, where the stylus stays still along the
// hole's axis, with dwell times just over the wizard's --dwell-s. The tour waits a few seconds
// first and then loops, so a wizard that starts late still sees every hole in order.
// The stylus's tip calibration is the truth; the block's registration is the truth moved by a
// known small rigid error, so every hole has a known true distance or angular error, different
// from hole to hole, which the report must give.
#include "calibration/axis_calibration.h"
#include "core/rigid_transform.h"
#include "core/tcp.h"
#include "core/transform_repository.h"
#include "preop/accuracy_block.h"
#include "tests/support/live_processes.h"
#include "tests/support/scenario_json.h"
#include "verify/live_touches.h"
#include "verify/s1_plan.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <Eigen/Geometry>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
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

const std::string kRoms = std::string(OSTNAV_SHARED_DIR) + "/data/plus/NdiToolDefinitions/";
const char* kSecret = "verify live test secret";
// The simulated stylus's tip in its marker frame.
const Eigen::Vector3d kTipInStylus(12.5, -4.0, -158.0);
// The reference, static 1.5 m in front of the Vega (as in wizard_live_test.cc).
const Rigid3 kReferenceToTracker = FromRotationVector(Eigen::Vector3d(0, -1.5707963267948966, 0),
                                                      Eigen::Vector3d(-40, -60, -1500));
// The tour's pace: the wizard takes a still stylus after kDwellS (--dwell-s); the stylus stays
// a little longer in each hole, and moves between holes in kMoveS.
constexpr double kDwellS = 0.4;
constexpr double kTargetStopS = 0.6;
constexpr double kThroughStopS = 0.55;
constexpr double kMoveS = 0.3;
constexpr double kWaitS = 4.0;  // before the first hole (the server and the wizard start)
// How deep the stylus goes into a through hole.
constexpr double kThroughDepthMm = 6.0;

// The block (its frame is the image frame): its top towards the tracker, turned a little, its
// centre (90, 75, 16) about 1.55 m away.
Rigid3 BlockToTracker() {
  const Rigid3 turn = FromRotationVector(Eigen::Vector3d(0.1, -0.05, 0.3), Eigen::Vector3d::Zero());
  Rigid3 pose = turn;
  pose.translation() = Eigen::Vector3d(10, 20, -1550) - turn.linear() * Eigen::Vector3d(90, 75, 16);
  return pose;
}
// The registration's error, in the block frame: 0.6 degrees about an axis through the block's
// centre and 0.3 mm sideways, so the true error differs from hole to hole (0.3 to 1 mm, and 0.5
// to 0.6 degrees with the through holes' tilts).
Rigid3 RegistrationError() {
  const Eigen::Vector3d centre(90, 75, 16);
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(0.6 * M_PI / 180, Eigen::Vector3d(1, 2, 0.5).normalized()).matrix();
  Rigid3 error = Rigid3::Identity();
  error.linear() = r;
  error.translation() = centre - r * centre + Eigen::Vector3d(0.3, -0.15, 0.1);
  return error;
}

using test::ReadFile;
using test::WriteFile;

using test::Json3;
using test::JsonPose;

// The touch_tour motion of the plan: each target hole touched with the shaft 10 degrees off the
// hole's axis and rocking 12 degrees, each through hole entered along its axis.
std::string TourMotion(const preop::AccuracyBlock& block, const verify::LivePlan& plan) {
  std::string stops;
  auto add = [&](const Eigen::Vector3d& tip_in_block, const Eigen::Vector3d& shaft_in_block,
                 double dwell_s, double rock_deg) {
    const Eigen::Vector3d tip = BlockToTracker() * tip_in_block;
    const Eigen::Vector3d shaft = BlockToTracker().linear() * shaft_in_block;
    if (!stops.empty()) stops += ",\n";
    stops += "{\"point_mm\": " + Json3(tip) + ", \"shaft\": " + Json3(shaft) +
             ", \"dwell_s\": " + std::to_string(dwell_s) +
             ", \"rock_deg\": " + std::to_string(rock_deg) + "}";
  };
  for (int id : plan.target_hole_ids) {
    const preop::BlockHole& hole = verify::HoleById(block, id);
    const Eigen::Vector3d tilted =
        Eigen::AngleAxisd(10 * M_PI / 180, Eigen::Vector3d(1, 1, 0).normalized()) * hole.axis;
    add(hole.position_mm, tilted, kTargetStopS, 12);
  }
  for (int id : plan.axis_hole_ids) {
    const preop::BlockHole& hole = verify::HoleById(block, id);
    add(hole.position_mm - kThroughDepthMm * hole.axis, hole.axis, kThroughStopS, 0);
  }
  return "{\"type\": \"touch_tour\", \"tip_mm\": " + Json3(kTipInStylus) +
         ", \"move_s\": " + std::to_string(kMoveS) + ", \"start_s\": " + std::to_string(kWaitS) +
         ", \"lift_mm\": 10, \"loop\": true, \"stops\": [\n" + stops + "]}";
}

using Outcome = test::ProgramOutcome;

class VerifyLive : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("ostnav_verify_live_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "calibrations");
    WriteFile(dir_ / "secret.txt", std::string(kSecret) + "\n");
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

  // StylusTipToStylus as the pivot and axis wizards would have saved it: the true tip moved by
  // `tip_error_mm` (stylus frame), -Z along the true shaft (from the tip to the marker origin).
  void WriteTipCalibration(const Eigen::Vector3d& tip_error_mm) const {
    TransformRepository tip;
    tip.SetStatic("StylusTipToStylus",
                  calibration::TipToToolFromPivotAndAxis(kTipInStylus + tip_error_mm,
                                                         -kTipInStylus.normalized()));
    tip.SaveStatic(dir_ / "calibrations" / "StylusTipToStylus.json", "the truth");
  }

  void StartServer(const std::string& stylus_motion) {
    test::WriteStylusRoom(dir_, kRoms, kReferenceToTracker, stylus_motion, 5, kSecret);
    // --port 0: a free port (never the fixed ones other tests use).
    ASSERT_TRUE(server_.Start(Path("config.json"), dir_, 20)) << server_.Log();
    port_ = server_.port();
  }

  void StopServer() { server_.Stop(); }

  // ostnav-verify --live with `arguments`, bounded by `timeout` (coreutils).
  Outcome Verify(const std::string& arguments) const {
    return test::RunProgram(
        "ostnav-verify --live --secret-file " + Path("secret.txt").string() + " " + arguments,
        Path("verify"), 150);
  }

  fs::path dir_;
  test::ServerProcess server_;
  int port_ = 0;
};

std::string LiveArguments(int port, const fs::path& registration, const fs::path& report, int holes,
                          int through) {
  return "--server 127.0.0.1:" + std::to_string(port) + " --registration " + registration.string() +
         " --holes " + std::to_string(holes) + " --through-holes " + std::to_string(through) +
         " --dwell-s " + std::to_string(kDwellS) + " --out " + report.string() +
         " --timeout-s 90 --max-mean-distance-mm 1.5 --max-mean-angle-deg 1.0 --json";
}

// 20 target holes touched and 6 through holes entered, in the order asked: each reported
// distance error is the true one within 0.15 mm and each angular error within 0.15 degrees (a
// measurement averages 0.4 s of 60 Hz poses at the Vega's 0.12 mm marker noise), the means
// within 0.08 mm and 0.08 degrees, and the report's files are written.
TEST_F(VerifyLive, MeasuresTargetAndThroughHolesWithTheirTrueErrors) {
  constexpr int kTargets = 20, kThrough = 6;
  const preop::AccuracyBlock block = preop::DesignAccuracyBlock(1);
  const verify::LivePlan plan = verify::PlanLiveSession(block, kTargets, kThrough);
  WriteTipCalibration(Eigen::Vector3d::Zero());
  StartServer(TourMotion(block, plan));

  const Outcome o = Verify(
      LiveArguments(port_, Path("ReferenceToImage.json"), Path("report"), kTargets, kThrough));
  ASSERT_EQ(o.exit_code, 0) << o.out << o.err;
  std::cout << "[ wizard   ] " << std::count(o.err.begin(), o.err.end(), '\n')
            << " lines; the first ones:\n"
            << o.err.substr(0, 1500) << "\n";
  EXPECT_NE(o.err.find("first: hole " + std::to_string(plan.target_hole_ids.front())),
            std::string::npos)
      << o.err;
  EXPECT_NE(o.err.find("next: through hole " + std::to_string(plan.axis_hole_ids.front())),
            std::string::npos)
      << o.err;
  EXPECT_NE(o.err.find("running mean"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("Stylus OK  Reference OK"), std::string::npos) << o.err;

  const nlohmann::json summary = nlohmann::json::parse(o.out);
  ASSERT_EQ(summary["live"]["holes_measured"], kTargets + kThrough) << o.out;
  EXPECT_TRUE(summary["live"]["untouched"].empty());
  EXPECT_EQ(summary["live"]["far_touches"], 0);
  EXPECT_TRUE(summary["acceptance"]["passed"].get<bool>());
  double sum_distance = 0, sum_angle = 0;
  std::map<int, bool> seen;
  for (const nlohmann::json& m : summary["live"]["measurements"]) {
    const int id = m["hole_id"];
    seen[id] = true;
    EXPECT_EQ(m["outcome"], "counted") << id;
    const preop::BlockHole& hole = verify::HoleById(block, id);
    if (hole.kind == preop::HoleKind::kTaper) {
      const double true_mm = (RegistrationError() * hole.position_mm - hole.position_mm).norm();
      const double reported_mm = m["error_mm"];
      sum_distance += true_mm;
      EXPECT_NEAR(reported_mm, true_mm, 0.15) << "hole " << id;
      std::cout << "[ measured ] hole " << id << ": reported " << reported_mm << " mm, true "
                << true_mm << " mm\n";
    } else {
      const Eigen::Vector3d moved = RegistrationError().linear() * hole.axis;
      const double true_deg = std::acos(std::min(1.0, moved.dot(hole.axis))) * 180 / M_PI;
      const double reported_deg = m["angle_error_deg"];
      sum_angle += true_deg;
      EXPECT_NEAR(reported_deg, true_deg, 0.15) << "through hole " << id;
      std::cout << "[ measured ] through hole " << id << ": reported " << reported_deg
                << " deg, true " << true_deg << " deg\n";
    }
  }
  EXPECT_EQ(seen.size(), static_cast<std::size_t>(kTargets + kThrough));
  EXPECT_NEAR(summary["mean_distance_mm"].get<double>(), sum_distance / kTargets, 0.08);
  EXPECT_NEAR(summary["mean_angle_deg"].get<double>(), sum_angle / kThrough, 0.08);
  std::cout << "[ measured ] mean distance: reported " << summary["mean_distance_mm"].get<double>()
            << " mm, true " << sum_distance / kTargets << " mm; mean angle: reported "
            << summary["mean_angle_deg"].get<double>() << " deg, true " << sum_angle / kThrough
            << " deg\n";
  // The same report as --simulate: every hole in holes.csv, the summary, the page.
  EXPECT_TRUE(fs::exists(Path("report/report.html")));
  const nlohmann::json written = nlohmann::json::parse(ReadFile(Path("report/summary.json")));
  EXPECT_NEAR(written["mean_distance_mm"].get<double>(), summary["mean_distance_mm"].get<double>(),
              1e-9);
  EXPECT_NEAR(written["mean_angle_deg"].get<double>(), summary["mean_angle_deg"].get<double>(),
              1e-9);
  const std::string csv = ReadFile(Path("report/holes.csv"));
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), kTargets + kThrough + 1) << csv;
}

// A tip calibration 2 mm off (a broken pivot, on purpose): every hole is still taken (2 mm is
// within the gate), but the mean distance error is about 2 mm, over the limit: exit 2, FAILED.
TEST_F(VerifyLive, ATwoMillimetreTipErrorFailsTheVerification) {
  constexpr int kTargets = 6;
  const preop::AccuracyBlock block = preop::DesignAccuracyBlock(1);
  const verify::LivePlan plan = verify::PlanLiveSession(block, kTargets, 0);
  WriteTipCalibration(Eigen::Vector3d(2.0, 0, 0));
  StartServer(TourMotion(block, plan));

  const Outcome o =
      Verify(LiveArguments(port_, Path("ReferenceToImage.json"), Path("report"), kTargets, 0));
  ASSERT_EQ(o.exit_code, 2) << o.out << o.err;
  const nlohmann::json summary = nlohmann::json::parse(o.out);
  EXPECT_EQ(summary["live"]["holes_measured"], kTargets) << o.out;
  EXPECT_FALSE(summary["acceptance"]["passed"].get<bool>());
  const double mean_mm = summary["mean_distance_mm"].get<double>();
  EXPECT_GT(mean_mm, 1.5);
  EXPECT_LT(mean_mm, 3.2);
  EXPECT_NE(o.err.find("FAILED"), std::string::npos) << o.err;
  std::cout << "[ measured ] with the tip 2 mm off: mean distance error " << mean_mm << " mm\n";
}

// No server at the address: exit 1, saying which address could not be reached; a registration
// file without ReferenceToImage: exit 2 naming the file, before any connection.
TEST_F(VerifyLive, MissingServerAndWrongRegistrationAreErrors) {
  WriteTipCalibration(Eigen::Vector3d::Zero());  // a file without ReferenceToImage
  int free_port = 0;
  {
    TcpListener probe(0);
    free_port = probe.port();
  }
  const Outcome missing = Verify("--server 127.0.0.1:" + std::to_string(free_port) +
                                 " --registration " + Path("ReferenceToImage.json").string() +
                                 " --holes 6 --through-holes 0 --out " + Path("report").string());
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
