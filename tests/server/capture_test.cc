// Calibration captures through the command handler, fed by a FrameBus and a transform
// repository driven by simulated motion (sim/motion.h, seeded tracker noise): a pivot capture
// gives the same tip and pivot as `ostnav-calibrate pivot --json` run as a real program on the
// captured frames' sequence file (to 1e-6 mm), close to the simulated truth; accepting writes a
// new version and keeps the old one; a capture with too little rotation is refused, says why
// and writes no calibration; an axis capture finds the shaft; a points capture the landmark.
#include "server/capture/calibration_capture.h"

#include "core/clock.h"
#include "core/refused_input.h"
#include "core/rigid_transform.h"
#include "core/sequence_file.h"
#include "core/transform_repository.h"
#include "server/calibration_store.h"
#include "server/commands/command_handler.h"
#include "server/frame_bus.h"
#include "sim/motion.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace ostnav::server {
namespace {

namespace fs = std::filesystem;

const Eigen::Vector3d kTipInStylus(12.5, -4.0, -158.0);
const char* kSecret = "correct horse battery staple";

Eigen::Vector3d ParseVector(const std::string& text) {
  std::istringstream stream(text);
  Eigen::Vector3d v;
  stream >> v.x() >> v.y() >> v.z();
  return v;
}

std::size_t NumberCount(const std::string& text) {
  std::istringstream stream(text);
  std::size_t count = 0;
  for (double value; stream >> value;) ++count;
  return count;
}

// "x y z;x y z" from a reply.
std::vector<Eigen::Vector3d> ParsePoints(const std::string& text) {
  std::vector<Eigen::Vector3d> points;
  std::stringstream all(text);
  for (std::string item; std::getline(all, item, ';');) points.push_back(ParseVector(item));
  return points;
}

// StylusToReference for a technician touching divots hands-free: the tip rests on each point
// for `dwell_s` while the shaft rocks 12 degrees either way about the tool's x axis once a
// second (about 60 mm of shaft sweep at the markers), then moves straight to the next point in
// `move_s` without rocking. After the last point it stays there, still.
class RockInDivots : public sim::Motion {
 public:
  RockInDivots(std::vector<Eigen::Vector3d> points, const Eigen::Matrix3d& orientation,
               double dwell_s, double move_s)
      : points_(std::move(points)), orientation_(orientation), dwell_s_(dwell_s), move_s_(move_s) {}

  Rigid3 ToolToTracker(double t) const override {
    const double cycle = dwell_s_ + move_s_;
    const std::size_t k = static_cast<std::size_t>(std::max(0.0, t) / cycle);
    if (k + 1 >= points_.size() &&
        t >= static_cast<double>(points_.size() - 1) * cycle + dwell_s_) {
      return At(points_.back(), 0.0);
    }
    const double local = t - static_cast<double>(k) * cycle;
    if (local < dwell_s_) {
      return At(points_[k], 12.0 * M_PI / 180 * std::sin(2 * M_PI * local));
    }
    const double s = (local - dwell_s_) / move_s_;
    return At((1 - s) * points_[k] + s * points_[k + 1], 0.0);
  }

 private:
  Rigid3 At(const Eigen::Vector3d& tip_position, double rock_rad) const {
    Rigid3 pose = Rigid3::Identity();
    pose.linear() = orientation_ * Eigen::AngleAxisd(rock_rad, Eigen::Vector3d::UnitX()).matrix();
    pose.translation() = tip_position - pose.linear() * kTipInStylus;
    return pose;
  }

  std::vector<Eigen::Vector3d> points_;
  Eigen::Matrix3d orientation_;
  double dwell_s_;
  double move_s_;
};

std::string ReadText(const fs::path& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

// A running server's parts, minus the devices: the test moves the tools itself.
class CaptureTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("ostnav_capture_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    repository_.DeclareLive("StylusToTracker", 1.0);
    repository_.DeclareLive("ReferenceToTracker", 1.0);
    store_ = std::make_unique<CalibrationStore>(repository_, std::vector<fs::path>{},
                                                dir_ / "calibrations");
    CommandHandlerOptions options;
    options.control_secret = kSecret;
    options.status = [] { return std::string("replay: playing"); };
    options.captures_folder = dir_ / "captures";
    handler_ = std::make_unique<CommandHandler>(bus_, repository_, nullptr, *store_, options);
    time_s_ = NowSeconds();
  }
  void TearDown() override {
    handler_.reset();
    fs::remove_all(dir_);
  }

  CommandReply Command(const std::string& xml) {
    return ParseCommandReply(handler_->HandleText(xml, std::string(kSecret), "test"));
  }

  // Moves the stylus (StylusToReference from `stylus`) and the reference (a head-like motion)
  // for `frames` frames at 20 Hz, with seeded noise of about 0.1 mm on the stylus, feeding the
  // repository and publishing a frame after each, as the tracking server does.
  void Drive(const sim::Motion& stylus_to_reference, int frames, unsigned seed) {
    std::mt19937 random(seed);
    std::normal_distribution<double> noise(0.0, 1.0);
    const auto reference = sim::MakeHeadLike(
        FromRotationVector(Eigen::Vector3d(0.1, -0.2, 0.05), Eigen::Vector3d(50, -20, -950)), 2.0,
        1.0, seed);
    for (int i = 0; i < frames; ++i) {
      time_s_ += 0.05;
      const double t = time_s_ - start_s_;
      const Rigid3 reference_to_tracker = reference->ToolToTracker(t);
      Rigid3 stylus_to_tracker = reference_to_tracker * stylus_to_reference.ToolToTracker(t);
      const Eigen::Vector3d rotation_noise(noise(random), noise(random), noise(random));
      const Eigen::Vector3d translation_noise(noise(random), noise(random), noise(random));
      stylus_to_tracker =
          FromRotationVector(2e-4 * rotation_noise, 0.1 * translation_noise) * stylus_to_tracker;
      repository_.UpdateLive("StylusToTracker",
                             TimedPose{stylus_to_tracker, PoseStatus::kOk, time_s_, {}});
      repository_.UpdateLive("ReferenceToTracker",
                             TimedPose{reference_to_tracker, PoseStatus::kOk, time_s_, {}});
      PublishedFrame frame;
      frame.sequence = ++sequence_;
      frame.time_s = time_s_;
      frame.trigger = "test";
      frame.transforms.push_back(
          {"ReferenceToTracker", repository_.Get("Reference", "Tracker", time_s_).pose, ""});
      bus_.Publish(frame);
    }
  }

  // The tip pivots about kPivotInReference with a 25 degree cone.
  std::unique_ptr<sim::Motion> PivotMotion() const {
    return sim::MakePivot(Central(), kTipInStylus, 25.0, 4.0);
  }
  Rigid3 Central() const {
    return FromRotationVector(Eigen::Vector3d(0.2, 0.1, 0), Eigen::Vector3d(30, 40, 120));
  }

  fs::path dir_;
  TransformRepository repository_;
  FrameBus bus_;
  std::unique_ptr<CalibrationStore> store_;
  std::unique_ptr<CommandHandler> handler_;
  double start_s_ = NowSeconds();
  double time_s_ = 0;
  std::uint64_t sequence_ = 0;
};

struct Program {
  int exit_code = -1;
  std::string out;
};

Program RunCalibrate(const std::string& arguments, const fs::path& dir) {
  const fs::path out = dir / "calibrate.out";
  const std::string command = std::string(OSTNAV_BINARY_DIR) + "/bin/ostnav-calibrate " +
                              arguments + " > " + out.string() + " 2> " + (dir / "err").string();
  const int status = std::system(command.c_str());
  Program program;
  program.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  program.out = ReadText(out);
  return program;
}

TEST_F(CaptureTest, PivotThroughCommandsMatchesTheOfflineProgramAndAcceptKeepsVersions) {
  const CommandReply start =
      Command(R"(<Command Name="StartCapture" Kind="pivot" Tool="Stylus" Poses="100"/>)");
  ASSERT_TRUE(start.result) << start.message;
  EXPECT_EQ(start.Field("Reference"), "Reference");  // the graph has it, so it is the default
  EXPECT_TRUE(handler_->capture_running());
  const auto motion = PivotMotion();
  Drive(*motion, 120, 1);

  // Only poses that moved 3 mm and turned 5 degrees since the last one taken count: at about
  // 2 degrees per frame, about one frame in three; every frame is either taken or redundant.
  CommandReply progress = Command(R"(<Command Name="GetCaptureProgress"/>)");
  ASSERT_TRUE(progress.result) << progress.message;
  const int taken = std::stoi(progress.Field("Taken"));
  EXPECT_EQ(taken + std::stoi(progress.Field("Redundant")), 120);
  EXPECT_GT(taken, 20);
  EXPECT_LT(taken, 70);
  EXPECT_EQ(progress.Field("Wanted"), "100");
  EXPECT_EQ(progress.Field("Complete"), "false");
  EXPECT_GT(std::stod(progress.Field("RotationSpreadDeg")), 15.0);

  Drive(*motion, 400, 2);  // more than wanted: the capture stops taking at 100
  progress = Command(R"(<Command Name="GetCaptureProgress"/>)");
  EXPECT_EQ(progress.Field("Taken"), "100");
  EXPECT_EQ(progress.Field("Complete"), "true");

  const CommandReply stop = Command(R"(<Command Name="StopCapture"/>)");
  ASSERT_TRUE(stop.result) << stop.message;
  EXPECT_EQ(stop.Field("Quality"), "good") << stop.Field("QualityReason");
  EXPECT_EQ(stop.Field("Acceptable"), "true");
  EXPECT_EQ(stop.Field("TransformName"), "StylusTipToStylus");
  const Eigen::Vector3d tip = ParseVector(stop.Field("TipInToolMm"));
  const Eigen::Vector3d pivot = ParseVector(stop.Field("PivotInReferenceMm"));
  // Near the simulated truth (0.1 mm noise per pose).
  EXPECT_LT((tip - kTipInStylus).norm(), 0.3) << tip.transpose();
  EXPECT_LT((pivot - Central() * kTipInStylus).norm(), 0.3) << pivot.transpose();
  EXPECT_TRUE(handler_->has_pending_result());

  // The captured frames' file, calibrated offline by the real program: the same numbers.
  const fs::path captured = stop.Field("SequenceFile");
  ASSERT_TRUE(fs::exists(captured));
  EXPECT_EQ(ReadSequenceFile(captured).frames.size(), 100u);  // the poses taken, no copies
  const Program offline = RunCalibrate(
      "pivot --recording " + captured.string() + " --tool StylusToReference --json", dir_);
  ASSERT_EQ(offline.exit_code, 0) << offline.out << ReadText(dir_ / "err");
  const nlohmann::json json = nlohmann::json::parse(offline.out);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(json["tip_offset_mm"][k].get<double>(), tip[k], 1e-6);
    EXPECT_NEAR(json["pivot_point_mm"][k].get<double>(), pivot[k], 1e-6);
  }
  EXPECT_EQ(json["usable"].get<int>(), 100);
  EXPECT_EQ(NumberCount(stop.Field("ResidualsMm")), 100u);  // one residual per pose

  // Accept: version 1 of a new file, and the repository has the tip.
  const CommandReply accept = Command(R"(<Command Name="AcceptCalibration"/>)");
  ASSERT_TRUE(accept.result) << accept.message;
  EXPECT_EQ(accept.Field("Version"), "1");
  const fs::path file = accept.Field("File");
  EXPECT_EQ(file, dir_ / "calibrations" / "StylusTipToStylus.json");
  const TransformResult tip_to_stylus = repository_.Get("StylusTip", "Stylus", time_s_);
  ASSERT_TRUE(tip_to_stylus.ok()) << tip_to_stylus.reason;
  EXPECT_LT((tip_to_stylus.pose.transform.translation() - tip).norm(), 1e-9);
  EXPECT_FALSE(handler_->has_pending_result());
  EXPECT_FALSE(Command(R"(<Command Name="AcceptCalibration"/>)").result);  // nothing pending
  const std::string version_1 = ReadText(file);

  // A second pivot, accepted: version 2, and version 1 kept beside it unchanged.
  ASSERT_TRUE(
      Command(R"(<Command Name="StartCapture" Kind="pivot" Tool="Stylus" Poses="30"/>)").result);
  Drive(*motion, 100, 3);
  ASSERT_TRUE(Command(R"(<Command Name="StopCapture"/>)").result);
  const CommandReply accept_2 = Command(R"(<Command Name="AcceptCalibration"/>)");
  ASSERT_TRUE(accept_2.result) << accept_2.message;
  EXPECT_EQ(accept_2.Field("Version"), "2");
  EXPECT_EQ(accept_2.Field("Previous"), file.string() + ".1");
  EXPECT_EQ(ReadText(file.string() + ".1"), version_1);
  EXPECT_NE(ReadText(file), version_1);
  TransformRepository reloaded;
  reloaded.LoadStatic(file);
  EXPECT_EQ(reloaded.Names(), std::vector<std::string>{"StylusTipToStylus"});
}

TEST_F(CaptureTest, AToolHeldStillAddsOnePoseNotCopies) {
  ASSERT_TRUE(
      Command(R"(<Command Name="StartCapture" Kind="pivot" Tool="Stylus" Poses="50"/>)").result);
  const auto still = sim::MakeStatic(Central());
  Drive(*still, 60, 4);
  const CommandReply progress = Command(R"(<Command Name="GetCaptureProgress"/>)");
  EXPECT_EQ(progress.Field("Taken"), "1");
  EXPECT_EQ(progress.Field("Redundant"), "59");
  const CommandReply stop = Command(R"(<Command Name="StopCapture"/>)");
  EXPECT_FALSE(stop.result);  // one pose is no pivot
  EXPECT_NE(stop.message.find("refused"), std::string::npos) << stop.message;
  EXPECT_FALSE(handler_->has_pending_result());
}

TEST_F(CaptureTest, TooLittleRotationIsRefusedWithTheReasonAndWritesNoCalibration) {
  // Novelty off: every pose of the still tool is taken, and the pivot says why it is refused.
  ASSERT_TRUE(Command(R"(<Command Name="StartCapture" Kind="pivot" Tool="Stylus" Poses="50" )"
                      R"(Novelty="off"/>)")
                  .result);
  const auto still = sim::MakeStatic(Central());
  Drive(*still, 60, 4);
  const CommandReply stop = Command(R"(<Command Name="StopCapture"/>)");
  EXPECT_FALSE(stop.result);
  EXPECT_NE(stop.message.find("refused"), std::string::npos) << stop.message;
  EXPECT_NE(stop.message.find("tilt the tool further"), std::string::npos) << stop.message;
  EXPECT_FALSE(handler_->has_pending_result());
  EXPECT_FALSE(handler_->capture_running());
  const CommandReply accept = Command(R"(<Command Name="AcceptCalibration"/>)");
  EXPECT_FALSE(accept.result);
  EXPECT_FALSE(fs::exists(dir_ / "calibrations"));  // no calibration written at all
  EXPECT_FALSE(repository_.Get("StylusTip", "Stylus", time_s_).ok());
  // The captured poses stay on disk for diagnosis, and the program refuses them the same way.
  const Program offline = RunCalibrate(
      "pivot --recording " + stop.Field("SequenceFile") + " --tool StylusToReference", dir_);
  EXPECT_EQ(offline.exit_code, 2);
}

TEST_F(CaptureTest, AxisNeedsTheTipThenFindsTheShaft) {
  // Without a tip the axis capture is refused, saying what to do.
  const CommandReply refused =
      Command(R"(<Command Name="StartCapture" Kind="axis" Tool="Stylus"/>)");
  EXPECT_FALSE(refused.result);
  EXPECT_NE(refused.message.find("accept a pivot calibration first"), std::string::npos)
      << refused.message;

  repository_.SetStatic("StylusTipToStylus", calibration::TipToToolFromPivot(kTipInStylus));
  ASSERT_TRUE(
      Command(R"(<Command Name="StartCapture" Kind="axis" Tool="Stylus" Poses="100"/>)").result);
  const Eigen::Vector3d shaft = -kTipInStylus.normalized();  // from the tip to the markers
  const auto spin = sim::MakeSpin(Central(), kTipInStylus, shaft, 120.0, 4.0);
  Drive(*spin, 100, 5);
  const CommandReply stop = Command(R"(<Command Name="StopCapture"/>)");
  ASSERT_TRUE(stop.result) << stop.message;
  const Eigen::Vector3d axis = ParseVector(stop.Field("AxisInTool"));
  EXPECT_LT(std::acos(std::min(1.0, axis.dot(shaft))), 0.5 * M_PI / 180) << axis.transpose();
  EXPECT_EQ(stop.Field("TransformName"), "StylusTipToStylus");
  ASSERT_TRUE(Command(R"(<Command Name="AcceptCalibration"/>)").result);
}

TEST_F(CaptureTest, PointsCaptureGivesTheLandmark) {
  repository_.SetStatic("StylusTipToStylus", calibration::TipToToolFromPivot(kTipInStylus));
  ASSERT_TRUE(Command(R"(<Command Name="StartCapture" Kind="points" Tool="StylusTip" Poses="30"/>)")
                  .result);
  const auto still = sim::MakeStatic(Central());
  Drive(*still, 30, 6);
  const CommandReply stop = Command(R"(<Command Name="StopCapture"/>)");
  ASSERT_TRUE(stop.result) << stop.message;
  const Eigen::Vector3d point = ParseVector(stop.Field("PointInReferenceMm"));
  EXPECT_LT((point - Central() * kTipInStylus).norm(), 0.3) << point.transpose();
  EXPECT_LT(std::stod(stop.Field("PointRmsMm")), 0.5);
  EXPECT_EQ(stop.Field("Acceptable"), "false");  // a landmark is not a calibration
  EXPECT_FALSE(handler_->has_pending_result());
}

TEST_F(CaptureTest, LandmarksCaptureFindsEachDivotHandsFree) {
  // Without a calibrated tip there is nothing to hold still: refused, saying what to do.
  const CommandReply refused =
      Command(R"(<Command Name="StartCapture" Kind="landmarks" Tool="Stylus"/>)");
  EXPECT_FALSE(refused.result);
  EXPECT_NE(refused.message.find("accept a pivot calibration first"), std::string::npos)
      << refused.message;

  repository_.SetStatic("StylusTipToStylus", calibration::TipToToolFromPivot(kTipInStylus));
  ASSERT_TRUE(
      Command(R"(<Command Name="StartCapture" Kind="landmarks" Tool="Stylus" Poses="3"/>)").result);
  const std::vector<Eigen::Vector3d> divots = {
      {20, 30, 110}, {70, 35, 100}, {40, 90, 130}};  // in the reference frame
  const RockInDivots touching(divots, Central().linear(), 2.0, 1.0);
  Drive(touching, 90, 7);  // 4.5 s: the first two divots
  CommandReply progress = Command(R"(<Command Name="GetCaptureProgress"/>)");
  EXPECT_EQ(progress.Field("Taken"), "2");
  EXPECT_EQ(ParsePoints(progress.Field("Landmarks")).size(), 2u);
  EXPECT_EQ(progress.Field("Complete"), "false");
  Drive(touching, 120, 8);  // the third, then still on it (no second landmark there)
  progress = Command(R"(<Command Name="GetCaptureProgress"/>)");
  EXPECT_EQ(progress.Field("Taken"), "3");
  EXPECT_EQ(progress.Field("Complete"), "true");

  const CommandReply stop = Command(R"(<Command Name="StopCapture"/>)");
  ASSERT_TRUE(stop.result) << stop.message;
  const std::vector<Eigen::Vector3d> found = ParsePoints(stop.Field("Landmarks"));
  ASSERT_EQ(found.size(), 3u);
  for (std::size_t i = 0; i < divots.size(); ++i) {
    // 0.1 mm noise per pose, averaged over the 1 s window: well within 0.2 mm.
    EXPECT_LT((found[i] - divots[i]).norm(), 0.2) << i << ": " << found[i].transpose();
  }
  EXPECT_EQ(NumberCount(stop.Field("LandmarkRmsMm")), 3u);
  EXPECT_FALSE(handler_->has_pending_result());  // registration input, not a calibration
}

// LandmarkRule="filtered" puts calibration/landmark_detector.h's filtered rule in force: its
// 1.2 s window finds each divot of a 2 s dwell, and none of a 1.1 s dwell (with PLUS's 1 s
// rule the same 1.1 s dwells give a landmark: measured).
// A rule other than plus|filtered, or one on a capture that is not of landmarks, is refused.
TEST_F(CaptureTest, LandmarkRuleFilteredIsInForceAndABadRuleIsRefused) {
  repository_.SetStatic("StylusTipToStylus", calibration::TipToToolFromPivot(kTipInStylus));
  const CommandReply bad = Command(
      R"(<Command Name="StartCapture" Kind="landmarks" Tool="Stylus" LandmarkRule="mean"/>)");
  EXPECT_FALSE(bad.result);
  EXPECT_NE(bad.message.find("LandmarkRule"), std::string::npos) << bad.message;
  EXPECT_NE(bad.message.find("'mean'"), std::string::npos) << bad.message;
  const CommandReply not_landmarks = Command(
      R"(<Command Name="StartCapture" Kind="points" Tool="StylusTip" LandmarkRule="filtered"/>)");
  EXPECT_FALSE(not_landmarks.result);
  EXPECT_NE(not_landmarks.message.find("a landmarks capture only"), std::string::npos)
      << not_landmarks.message;
  EXPECT_FALSE(handler_->capture_running());

  const std::vector<Eigen::Vector3d> divots = {{20, 30, 110}, {70, 35, 100}, {40, 90, 130}};
  ASSERT_TRUE(Command(R"(<Command Name="StartCapture" Kind="landmarks" Tool="Stylus" Poses="3" )"
                      R"(LandmarkRule="filtered"/>)")
                  .result);
  const RockInDivots short_dwells(divots, Central().linear(), 1.1, 1.0);
  Drive(short_dwells, 60, 9);  // 3 s: the first two divots, 1.1 s each
  EXPECT_EQ(Command(R"(<Command Name="GetCaptureProgress"/>)").Field("Taken"), "0");
  Command(R"(<Command Name="StopCapture"/>)");

  ASSERT_TRUE(Command(R"(<Command Name="StartCapture" Kind="landmarks" Tool="Stylus" Poses="3" )"
                      R"(LandmarkRule="filtered"/>)")
                  .result);
  start_s_ = time_s_;  // the motion starts again at the first divot
  const RockInDivots touching(divots, Central().linear(), 2.0, 1.0);
  Drive(touching, 210, 10);  // 10.5 s: all three divots
  const CommandReply stop = Command(R"(<Command Name="StopCapture"/>)");
  ASSERT_TRUE(stop.result) << stop.message;
  const std::vector<Eigen::Vector3d> found = ParsePoints(stop.Field("Landmarks"));
  ASSERT_EQ(found.size(), 3u) << stop.Field("Landmarks");
  for (std::size_t i = 0; i < divots.size(); ++i) {
    EXPECT_LT((found[i] - divots[i]).norm(), 0.2) << i << ": " << found[i].transpose();
  }
}

TEST_F(CaptureTest, SurfaceCaptureTakesAPointPerSpacingTravelled) {
  repository_.SetStatic("StylusTipToStylus", calibration::TipToToolFromPivot(kTipInStylus));
  ASSERT_TRUE(Command(R"(<Command Name="StartCapture" Kind="surface" Tool="StylusTip" )"
                      R"(Poses="500" SpacingMm="2"/>)")
                  .result);
  // The tip slides 1 mm per frame along x (a sweep at 20 mm/s), the stylus held at one angle.
  const Rigid3 from = Central();
  Rigid3 to = from;
  to.translation() += Eigen::Vector3d(60, 0, 0);
  const auto sweep = sim::MakeSweep(from, to, 6.0);  // 60 mm in 3 s, 60 frames
  Drive(*sweep, 60, 9);
  const CommandReply stop = Command(R"(<Command Name="StopCapture"/>)");
  ASSERT_TRUE(stop.result) << stop.message;
  const std::vector<Eigen::Vector3d> points = ParsePoints(stop.Field("Points"));
  // About one point per 2 mm of the 60 mm travelled (the sweep slows at its end).
  EXPECT_GE(points.size(), 18u);
  EXPECT_LE(points.size(), 34u);
  EXPECT_EQ(std::to_string(points.size()), stop.Field("Taken"));
  const Eigen::Vector3d tip_start = from * kTipInStylus;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d offset = points[i] - tip_start;
    EXPECT_LT(std::hypot(offset.y(), offset.z()), 1.0) << i;  // on the line swept (noise 0.3 mm)
    if (i > 0) {
      EXPECT_GE((points[i] - points[i - 1]).norm(), 2.0) << i;
    }
  }
}

TEST_F(CaptureTest, BadCaptureRequestsAreRefused) {
  EXPECT_FALSE(Command(R"(<Command Name="StartCapture" Kind="twirl" Tool="Stylus"/>)").result);
  EXPECT_FALSE(Command(R"(<Command Name="StartCapture" Kind="pivot"/>)").result);
  EXPECT_FALSE(Command(R"(<Command Name="StartCapture" Kind="pivot" Tool="Wand"/>)").result);
  EXPECT_FALSE(
      Command(R"(<Command Name="StartCapture" Kind="pivot" Tool="Stylus" Poses="-3"/>)").result);
  EXPECT_FALSE(
      Command(R"(<Command Name="StartCapture" Kind="pivot" Tool="Stylus" Novelty="maybe"/>)")
          .result);
  EXPECT_FALSE(
      Command(R"(<Command Name="StartCapture" Kind="surface" Tool="Stylus" SpacingMm="x"/>)")
          .result);
  EXPECT_FALSE(Command(R"(<Command Name="StopCapture"/>)").result);  // none running
  EXPECT_FALSE(Command(R"(<Command Name="GetCaptureProgress"/>)").result);
  ASSERT_TRUE(Command(R"(<Command Name="StartCapture" Kind="pivot" Tool="Stylus"/>)").result);
  EXPECT_FALSE(Command(R"(<Command Name="StartCapture" Kind="pivot" Tool="Stylus"/>)").result);
}

// The capture alone, fed by frames that publish the captured transform directly: a sample seen
// twice (a watchdog frame) counts once, and not-OK samples are kept but not taken.
TEST(CalibrationCapture, TakesEachSampleOnceAndCountsTheNotOk) {
  CaptureSpec spec;
  spec.tool = "Stylus";
  spec.wanted_poses = 3;
  CalibrationCapture capture(spec, nullptr);
  auto frame = [](double time_s, PoseStatus status) {
    PublishedFrame f;
    f.time_s = time_s;
    f.transforms.push_back(
        {"StylusToReference", TimedPose{Rigid3::Identity(), status, time_s, {}}, ""});
    return f;
  };
  capture.OnFrame(frame(1.0, PoseStatus::kOk));
  capture.OnFrame(frame(1.0, PoseStatus::kOk));  // the same sample again
  capture.OnFrame(frame(1.1, PoseStatus::kMissing));
  capture.OnFrame(frame(1.2, PoseStatus::kOk));
  CaptureProgress progress = capture.Progress();
  EXPECT_EQ(progress.taken, 2);
  EXPECT_EQ(progress.skipped, 1);
  EXPECT_FALSE(progress.complete());
  capture.OnFrame(frame(1.3, PoseStatus::kOk));
  capture.OnFrame(frame(1.4, PoseStatus::kOk));  // beyond the wanted 3
  progress = capture.Progress();
  EXPECT_EQ(progress.taken, 3);
  EXPECT_TRUE(progress.complete());
  EXPECT_THROW(capture.Finish(), RefusedInput);  // 3 poses: too few for a pivot

  spec.kind = CaptureKind::kAxis;
  EXPECT_THROW(CalibrationCapture(spec, nullptr), std::invalid_argument);  // no tip
  EXPECT_EQ(CaptureKindFromString("axis"), CaptureKind::kAxis);
  EXPECT_EQ(CaptureKindFromString("Axis"), std::nullopt);
}

}  // namespace
}  // namespace ostnav::server
