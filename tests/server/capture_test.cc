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
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>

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
      Command(R"(<Command Name="StartCapture" Kind="pivot" Tool="Stylus" Poses="200"/>)");
  ASSERT_TRUE(start.result) << start.message;
  EXPECT_EQ(start.Field("Reference"), "Reference");  // the graph has it, so it is the default
  EXPECT_TRUE(handler_->capture_running());
  const auto motion = PivotMotion();
  Drive(*motion, 120, 1);

  CommandReply progress = Command(R"(<Command Name="GetCaptureProgress"/>)");
  ASSERT_TRUE(progress.result) << progress.message;
  EXPECT_EQ(progress.Field("Taken"), "120");
  EXPECT_EQ(progress.Field("Wanted"), "200");
  EXPECT_EQ(progress.Field("Complete"), "false");
  EXPECT_GT(std::stod(progress.Field("RotationSpreadDeg")), 15.0);

  Drive(*motion, 150, 2);  // more than wanted: the capture stops taking at 200
  progress = Command(R"(<Command Name="GetCaptureProgress"/>)");
  EXPECT_EQ(progress.Field("Taken"), "200");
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
  EXPECT_EQ(ReadSequenceFile(captured).frames.size(), 200u);
  const Program offline = RunCalibrate(
      "pivot --recording " + captured.string() + " --tool StylusToReference --json", dir_);
  ASSERT_EQ(offline.exit_code, 0) << offline.out << ReadText(dir_ / "err");
  const nlohmann::json json = nlohmann::json::parse(offline.out);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(json["tip_offset_mm"][k].get<double>(), tip[k], 1e-6);
    EXPECT_NEAR(json["pivot_point_mm"][k].get<double>(), pivot[k], 1e-6);
  }
  EXPECT_EQ(json["usable"].get<int>(), 200);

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
      Command(R"(<Command Name="StartCapture" Kind="pivot" Tool="Stylus" Poses="100"/>)").result);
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

TEST_F(CaptureTest, TooLittleRotationIsRefusedWithTheReasonAndWritesNoCalibration) {
  ASSERT_TRUE(
      Command(R"(<Command Name="StartCapture" Kind="pivot" Tool="Stylus" Poses="50"/>)").result);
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

TEST_F(CaptureTest, BadCaptureRequestsAreRefused) {
  EXPECT_FALSE(Command(R"(<Command Name="StartCapture" Kind="twirl" Tool="Stylus"/>)").result);
  EXPECT_FALSE(Command(R"(<Command Name="StartCapture" Kind="pivot"/>)").result);
  EXPECT_FALSE(Command(R"(<Command Name="StartCapture" Kind="pivot" Tool="Wand"/>)").result);
  EXPECT_FALSE(
      Command(R"(<Command Name="StartCapture" Kind="pivot" Tool="Stylus" Poses="-3"/>)").result);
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
