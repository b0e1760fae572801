// The hand-eye capture (Kind="hand-eye") through the command handler: a body with markers
// (ReferenceToTracker, 60 Hz) and tags (ReferenceTagsToCamA, 15 Hz, sampled between the
// tracker's samples) moved by a head-like motion, with seeded noise, feeding a transform
// repository and a FrameBus as the tracking server does. The capture pairs each camera sample
// with the tracker interpolated at its time, keeps only novel pairs where both are OK, solves
// AX = YB near the truth (aligning the two in time first: a tracker that stamps late is found
// out), writes both transforms of every pair to its sequence file, and on
// accept saves CamAToTracker (loaded) and ReferenceTagsToReference (written; not loaded, since
// the camera already places the tags) as new versions. Without accept nothing is written.
#include "server/capture/calibration_capture.h"

#include "core/clock.h"
#include "core/rigid_transform.h"
#include "core/sequence_file.h"
#include "core/transform_repository.h"
#include "server/calibration_store.h"
#include "server/commands/command_handler.h"
#include "server/frame_bus.h"
#include "sim/motion.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace ostnav::server {
namespace {

namespace fs = std::filesystem;

const char* kSecret = "hand-eye test secret";

// The truth: where the camera is in the tracker's frame, and where the tags sit on the markers.
const Rigid3 kCamToTracker =
    FromRotationVector(Eigen::Vector3d(-0.08, 2.75, 0.42), Eigen::Vector3d(-250, -200, -300));
const Rigid3 kTagsToMarkers =
    FromRotationVector(Eigen::Vector3d(0.3, -0.2, 0.1), Eigen::Vector3d(20, -15, 40));

double AngleDeg(const Rigid3& a, const Rigid3& b) {
  return RotationAngleBetween(a.linear(), b.linear()) * 180 / M_PI;
}

class HandEyeCaptureTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("ostnav_hand_eye_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    repository_.DeclareLive("ReferenceToTracker", 1.0);
    repository_.DeclareLive("ReferenceTagsToCamA", 1.0);
    store_ = std::make_unique<CalibrationStore>(repository_, std::vector<fs::path>{},
                                                dir_ / "calibrations");
    CommandHandlerOptions options;
    options.control_secret = kSecret;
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

  // `seconds` of the body moving (head-like, 20 mm and 12 degrees RMS) 0.9 m in front of the
  // tracker: the tracker's sample every 1/60 s, the camera's every fourth, 7 ms after it (so the
  // pair waits for the next tracker sample). Tracker noise 0.1 mm; the camera's below.
  // The camera misses the tags while `camera_hidden`.
  // With tracker_late_s the tracker stamps each sample that much after the instant it measured
  // (as the NDI driver stamps a polled reply on arrival), the camera at exposure.
  void Drive(double seconds, unsigned seed, bool camera_hidden = false,
             double tracker_late_s = 0.0) {
    std::mt19937 random(seed);
    std::normal_distribution<double> noise(0.0, 1.0);
    auto noisy = [&](double rotation_rad, double translation_mm) {
      return FromRotationVector(
          rotation_rad * Eigen::Vector3d(noise(random), noise(random), noise(random)),
          translation_mm * Eigen::Vector3d(noise(random), noise(random), noise(random)));
    };
    const auto body = sim::MakeHeadLike(
        FromRotationVector(Eigen::Vector3d(0, -1.5708, 0), Eigen::Vector3d(-40, -60, -900)), 40.0,
        15.0, seed);
    const int steps = static_cast<int>(seconds * 60);
    for (int i = 0; i < steps; ++i) {
      time_s_ += 1.0 / 60;
      const double t = time_s_ - start_s_;
      if (!tracker_silent_ || !tracker_silent_(t)) {
        repository_.UpdateLive("ReferenceToTracker",
                               TimedPose{noisy(1e-4, 0.1) * body->ToolToTracker(t - tracker_late_s),
                                         PoseStatus::kOk,
                                         time_s_,
                                         {}});
        tracker_times_.push_back(time_s_);
        Publish(time_s_);
      }
      if (i % 4 == 0) {
        const double tc = time_s_ + 0.007;
        const Rigid3 tags_to_camera =
            kCamToTracker.inverse() * body->ToolToTracker(tc - start_s_) * kTagsToMarkers;
        repository_.UpdateLive(
            "ReferenceTagsToCamA",
            TimedPose{noisy(camera_noise_rad_, camera_noise_mm_) * tags_to_camera,
                      camera_hidden ? PoseStatus::kMissing : PoseStatus::kOk,
                      tc,
                      {}});
        Publish(tc);
      }
    }
  }

  void Publish(double time_s) {
    PublishedFrame frame;
    frame.sequence = ++sequence_;
    frame.time_s = time_s;
    frame.trigger = "test";
    bus_.Publish(frame);
  }

  static std::string StartXml(int poses) {
    return "<Command Name=\"StartCapture\" Kind=\"hand-eye\" Tool=\"Reference\" "
           "Reference=\"Tracker\" CameraTool=\"ReferenceTags\" Camera=\"CamA\" Poses=\"" +
           std::to_string(poses) + "\"/>";
  }

  // A hand-eye capture of 30 pairs, as StartCapture makes it, fed from the bus while alive.
  CaptureSpec Spec(const fs::path& sequence_file) const {
    CaptureSpec spec;
    spec.kind = CaptureKind::kHandEye;
    spec.tool = "Reference";
    spec.reference = "Tracker";
    spec.camera_tool = "ReferenceTags";
    spec.camera_frame = "CamA";
    spec.wanted_poses = 30;
    spec.novelty = calibration::PoseNoveltyOptions{5.0, 5.0};
    spec.sequence_file = sequence_file;
    return spec;
  }

  // The gap between the tracker samples Drive published around time_s (infinite outside them).
  double TrackerGapAround(double time_s) const {
    const auto after = std::lower_bound(tracker_times_.begin(), tracker_times_.end(), time_s);
    if (after == tracker_times_.end() || after == tracker_times_.begin()) {
      return std::numeric_limits<double>::infinity();
    }
    return *after == time_s ? 0.0 : *after - *(after - 1);
  }

  fs::path dir_;
  TransformRepository repository_;
  FrameBus bus_;
  std::unique_ptr<CalibrationStore> store_;
  std::unique_ptr<CommandHandler> handler_;
  double start_s_ = NowSeconds();
  double time_s_ = 0;
  std::uint64_t sequence_ = 0;
  // The camera's noise per axis (radians, millimetres) and, when set, the times (since start)
  // at which the tracker publishes nothing.
  double camera_noise_rad_ = 1.7e-3;
  double camera_noise_mm_ = 0.3;
  std::function<bool(double)> tracker_silent_;
  std::vector<double> tracker_times_;  // of every tracker sample published, in order
};

TEST_F(HandEyeCaptureTest, PairsSolveNearTheTruthAndAcceptSavesBothAsNewVersions) {
  const CommandReply start = Command(StartXml(30));
  ASSERT_TRUE(start.result) << start.message;
  EXPECT_EQ(start.Field("Kind"), "hand-eye");
  EXPECT_NE(start.Field("SequenceFile").find("HandEyeCapture_Reference_"), std::string::npos);
  Drive(40.0, 3);
  const CommandReply progress = Command(R"(<Command Name="GetCaptureProgress"/>)");
  ASSERT_TRUE(progress.result);
  EXPECT_EQ(progress.Field("Complete"), "true") << progress.message;
  EXPECT_NE(progress.Field("Redundant"), "0");  // the novelty filter at work

  const CommandReply stop = Command(R"(<Command Name="StopCapture"/>)");
  ASSERT_TRUE(stop.result) << stop.message;
  EXPECT_EQ(stop.Field("Taken"), "30");
  EXPECT_EQ(stop.Field("TransformName"), "CamAToTracker");
  EXPECT_EQ(stop.Field("SecondTransformName"), "ReferenceTagsToReference");
  EXPECT_EQ(stop.Field("Acceptable"), "true") << stop.Field("QualityReason");
  const Rigid3 cam_to_tracker = FromMatrix(ParseRowMajor(stop.Field("Matrix")));
  const Rigid3 tags_to_markers = FromMatrix(ParseRowMajor(stop.Field("SecondMatrix")));
  EXPECT_LT((cam_to_tracker.translation() - kCamToTracker.translation()).norm(), 2.0);
  EXPECT_LT(AngleDeg(cam_to_tracker, kCamToTracker), 0.3);
  EXPECT_LT((tags_to_markers.translation() - kTagsToMarkers.translation()).norm(), 1.5);
  EXPECT_LT(AngleDeg(tags_to_markers, kTagsToMarkers), 0.3);
  EXPECT_LT(std::stod(stop.Field("TranslationRmsMm")), 2.0);
  EXPECT_LT(std::stod(stop.Field("RotationRmsDeg")), 0.5);
  std::istringstream residuals(stop.Field("TranslationResidualsMm"));
  int count = 0;
  for (double value; residuals >> value;) ++count;
  EXPECT_EQ(count, 30);
  std::cout << "[ measured ] hand-eye CamAToTracker error "
            << (cam_to_tracker.translation() - kCamToTracker.translation()).norm() << " mm, "
            << AngleDeg(cam_to_tracker, kCamToTracker) << " deg\n";

  // The sequence file has both sides of every pair.
  const Sequence sequence = ReadSequenceFile(stop.Field("SequenceFile"));
  int ok_pairs = 0;
  for (const SequenceFrame& frame : sequence.frames) {
    ASSERT_EQ(frame.transforms.size(), 2u);
    EXPECT_EQ(frame.transforms[0].name, "ReferenceToTracker");
    EXPECT_EQ(frame.transforms[1].name, "ReferenceTagsToCamA");
    ok_pairs += frame.transforms[0].status == PoseStatus::kOk &&
                frame.transforms[1].status == PoseStatus::kOk;
  }
  EXPECT_EQ(ok_pairs, 30);

  const CommandReply accepted = Command(R"(<Command Name="AcceptCalibration"/>)");
  ASSERT_TRUE(accepted.result) << accepted.message;
  EXPECT_EQ(accepted.Field("TransformName"), "CamAToTracker");
  EXPECT_EQ(accepted.Field("Version"), "1");
  EXPECT_EQ(accepted.Field("SecondTransformName"), "ReferenceTagsToReference");
  EXPECT_EQ(accepted.Field("SecondLoaded"), "false");
  EXPECT_TRUE(fs::exists(dir_ / "calibrations" / "CamAToTracker.json"));
  EXPECT_TRUE(fs::exists(dir_ / "calibrations" / "ReferenceTagsToReference.json"));
  // CamAToTracker is in force: the tags are placed in the tracker's frame through the camera.
  EXPECT_TRUE(repository_.Get("CamA", "Tracker", time_s_).ok());

  // A second run and accept: version 2 of both, the first kept.
  ASSERT_TRUE(Command(StartXml(30)).result);
  Drive(40.0, 5);
  ASSERT_TRUE(Command(R"(<Command Name="StopCapture"/>)").result);
  const CommandReply again = Command(R"(<Command Name="AcceptCalibration"/>)");
  ASSERT_TRUE(again.result) << again.message;
  EXPECT_EQ(again.Field("Version"), "2");
  EXPECT_EQ(again.Field("SecondVersion"), "2");
  EXPECT_TRUE(fs::exists(again.Field("SecondPrevious")));
}

// The tracker stamps 25 ms late (the simulated Vicra through the NDI driver: 21 ms): paired at
// their stamps the body's motion in those 25 ms (40 mm and 15 degrees RMS at up to 1 Hz) puts
// CamAToTracker millimetres off; the capture finds the offset from the data and pairs at it.
TEST_F(HandEyeCaptureTest, ATrackerThatStampsLateIsAlignedInTimeBeforePairing) {
  ASSERT_TRUE(Command(StartXml(30)).result);
  Drive(40.0, 11, /*camera_hidden=*/false, /*tracker_late_s=*/0.025);
  const CommandReply stop = Command(R"(<Command Name="StopCapture"/>)");
  ASSERT_TRUE(stop.result) << stop.message;
  const double offset_ms = std::stod(stop.Field("TrackerTimeOffsetMs"));
  EXPECT_NEAR(offset_ms, 25.0, 2.0);
  EXPECT_EQ(stop.Field("Refined"), "true");
  const Rigid3 cam_to_tracker = FromMatrix(ParseRowMajor(stop.Field("Matrix")));
  const double error_mm = (cam_to_tracker.translation() - kCamToTracker.translation()).norm();
  const double error_deg = AngleDeg(cam_to_tracker, kCamToTracker);
  EXPECT_LT(error_mm, 1.0);
  EXPECT_LT(error_deg, 0.1);
  EXPECT_EQ(stop.Field("Acceptable"), "true") << stop.Field("QualityReason");
  std::cout << "[ measured ] tracker 25 ms late: offset found " << offset_ms
            << " ms, CamAToTracker error " << error_mm << " mm, " << error_deg << " deg\n";

  // The pairs as solved are in the aligned file: solved offline, they give the same result.
  const std::filesystem::path aligned = stop.Field("AlignedSequenceFile");
  ASSERT_FALSE(aligned.empty());
  const Sequence aligned_pairs = ReadSequenceFile(aligned);
  std::vector<calibration::HandEyePose> pairs;
  for (const SequenceFrame& frame : aligned_pairs.frames) {
    const SequenceTransform* tracker = frame.FindTransform("ReferenceToTracker");
    const SequenceTransform* camera = frame.FindTransform("ReferenceTagsToCamA");
    ASSERT_TRUE(tracker != nullptr && camera != nullptr);
    pairs.push_back({FromMatrix(tracker->matrix), FromMatrix(camera->matrix)});
  }
  EXPECT_GE(pairs.size(), 30u);
  const calibration::HandEyeResult offline =
      calibration::CalibrateHandEye(pairs, CaptureSpec{}.hand_eye_options);
  EXPECT_LT((offline.camera_to_tracker.translation() - cam_to_tracker.translation()).norm(), 0.01);
  EXPECT_LT(AngleDeg(offline.camera_to_tracker, cam_to_tracker), 0.001);

  // The same capture paired at the stamps as they are: far worse.
  CaptureSpec spec = Spec({});
  spec.hand_eye_align_time = false;
  CalibrationCapture unaligned(spec, &repository_);
  {
    FrameBus::Subscription subscription =
        bus_.Subscribe([&](const PublishedFrame& frame) { unaligned.OnFrame(frame); });
    Drive(40.0, 11, /*camera_hidden=*/false, /*tracker_late_s=*/0.025);
  }
  const CaptureResult as_stamped = unaligned.Finish();
  const double unaligned_mm =
      (as_stamped.transform.translation() - kCamToTracker.translation()).norm();
  std::cout << "[ measured ] paired at the stamps: CamAToTracker error " << unaligned_mm << " mm, "
            << AngleDeg(as_stamped.transform, kCamToTracker) << " deg\n";
  EXPECT_GT(unaligned_mm, 3 * error_mm);
}

TEST_F(HandEyeCaptureTest, PairsNeedBothSidesOkAndNothingIsWrittenWithoutAccept) {
  ASSERT_TRUE(Command(StartXml(30)).result);
  Drive(5.0, 7, /*camera_hidden=*/true);
  const CommandReply progress = Command(R"(<Command Name="GetCaptureProgress"/>)");
  EXPECT_EQ(progress.Field("Taken"), "0");
  EXPECT_NE(progress.Field("Skipped"), "0");
  Drive(40.0, 8);
  const CommandReply stop = Command(R"(<Command Name="StopCapture"/>)");
  ASSERT_TRUE(stop.result) << stop.message;
  EXPECT_EQ(stop.Field("Taken"), "30");
  // Not accepted: a new capture discards it, and no calibration file exists.
  ASSERT_TRUE(Command(StartXml(30)).result);
  ASSERT_TRUE(Command(R"(<Command Name="StopCapture"/>)").result == false);  // too few pairs
  EXPECT_FALSE(Command(R"(<Command Name="AcceptCalibration"/>)").result);
  EXPECT_FALSE(fs::exists(dir_ / "calibrations"));
}

// Every pair equally bad (the camera's noise 10x, 3 mm and 1 degree per axis): the weights come
// from the pairs' own spread, so few are outliers, but the residuals' RMS are beyond the absolute
// limits (2 mm, 0.5 degree): not acceptable, and the reason says so.
TEST_F(HandEyeCaptureTest, UniformlyNoisyPairsAreNotAcceptable) {
  camera_noise_rad_ = 1.7e-2;
  camera_noise_mm_ = 3.0;
  ASSERT_TRUE(Command(StartXml(30)).result);
  Drive(40.0, 13);
  const CommandReply stop = Command(R"(<Command Name="StopCapture"/>)");
  ASSERT_TRUE(stop.result) << stop.message;
  EXPECT_EQ(stop.Field("Taken"), "30");
  EXPECT_GE(5 * std::stoi(stop.Field("Inliers")), 4 * std::stoi(stop.Field("Usable")))
      << "the outlier share alone would have passed";
  EXPECT_GT(std::stod(stop.Field("TranslationRmsMm")), 2.0);
  EXPECT_EQ(stop.Field("Acceptable"), "false");
  EXPECT_EQ(stop.Field("Quality"), "poor");
  EXPECT_NE(stop.Field("QualityReason").find("translation residuals"), std::string::npos)
      << stop.Field("QualityReason");
  std::cout << "[ measured ] camera noise 3 mm / 1 deg: residuals "
            << stop.Field("TranslationRmsMm") << " mm, " << stop.Field("RotationRmsDeg")
            << " deg RMS, " << stop.Field("Inliers") << " of " << stop.Field("Usable")
            << " inliers\n";
}

// The tracker publishes nothing for 0.1 s of every 0.5 s (7 periods of 60 Hz between samples):
// interpolation bridges at most 3 periods (50 ms), so the pairs taken with the camera inside such
// a gap are not among the pairs as solved, and every pair solved had tracker samples 50 ms apart
// or closer around it. The rest still solve near the truth.
TEST_F(HandEyeCaptureTest, ACameraSampleInATrackerGapLongerThanThreePeriodsIsNotPaired) {
  tracker_silent_ = [](double t) { return std::fmod(t, 0.5) >= 0.2 && std::fmod(t, 0.5) < 0.3; };
  const fs::path file = dir_ / "gaps.igs.mha";
  CalibrationCapture capture(Spec(file), &repository_);
  {
    FrameBus::Subscription subscription =
        bus_.Subscribe([&](const PublishedFrame& frame) { capture.OnFrame(frame); });
    Drive(40.0, 17);
  }
  const CaptureResult result = capture.Finish();
  ASSERT_TRUE(result.hand_eye_time_offset);
  EXPECT_NEAR(result.hand_eye_time_offset->max_gap_s, 3.0 / 60, 1e-3);
  const double offset_s = result.hand_eye_time_offset->offset_s;

  int ok_pairs = 0, in_gaps = 0;
  for (const SequenceFrame& frame : ReadSequenceFile(file).frames) {
    if (frame.transforms[0].status != PoseStatus::kOk ||
        frame.transforms[1].status != PoseStatus::kOk) {
      continue;
    }
    ++ok_pairs;
    in_gaps += TrackerGapAround(frame.timestamp_s + offset_s) > 0.051;
  }
  EXPECT_EQ(ok_pairs, 30);
  EXPECT_GT(in_gaps, 0) << "no pair was taken in a gap: the test shows nothing";
  const Sequence aligned = ReadSequenceFile(result.aligned_sequence_file);
  EXPECT_EQ(static_cast<int>(aligned.frames.size()), ok_pairs - in_gaps);
  for (const SequenceFrame& frame : aligned.frames) {
    EXPECT_LE(TrackerGapAround(frame.timestamp_s + offset_s), 0.051) << frame.timestamp_s;
  }
  EXPECT_LT((result.transform.translation() - kCamToTracker.translation()).norm(), 2.0);
  EXPECT_LT(AngleDeg(result.transform, kCamToTracker), 0.3);
  std::cout << "[ measured ] " << in_gaps << " of " << ok_pairs
            << " pairs taken in tracker gaps of 117 ms, not paired\n";
}

// A capture left running: 1 s with the camera seeing the tags, 11 minutes without (40,000
// tracker samples, beyond the 36,000 kept at most), then again until 60 pairs are taken. The
// tracker samples far from every pair are dropped as the window slides, so the last pairs are
// aligned and solved like the first, and the window never holds more than 36,000.
TEST_F(HandEyeCaptureTest, ALongCaptureKeepsABoundedTrackerWindowAndPairsItsLastSamples) {
  const fs::path file = dir_ / "long.igs.mha";
  CaptureSpec spec = Spec(file);
  spec.wanted_poses = 60;
  CalibrationCapture capture(spec, &repository_);
  std::size_t most_kept = 0;
  {
    FrameBus::Subscription subscription = bus_.Subscribe([&](const PublishedFrame& frame) {
      capture.OnFrame(frame);
      if (frame.sequence % 1000 == 0) {
        most_kept = std::max(most_kept, capture.Progress().tracker_samples);
      }
    });
    Drive(1.0, 19);
    const int early = capture.Progress().taken;
    EXPECT_GT(early, 0);
    EXPECT_LT(early, 60);
    Drive(670.0, 19, /*camera_hidden=*/true);
    for (int chunk = 0; chunk < 20 && !capture.Progress().complete(); ++chunk) Drive(5.0, 19);
  }
  ASSERT_TRUE(capture.Progress().complete());
  EXPECT_GT(tracker_times_.size(), 40000u);
  EXPECT_LE(most_kept, 36000u);
  EXPECT_LT(capture.Progress().tracker_samples, tracker_times_.size() / 2);
  const CaptureResult result = capture.Finish();
  const Sequence aligned = ReadSequenceFile(result.aligned_sequence_file);
  EXPECT_EQ(aligned.frames.size(), 60u) << "every pair, the last ones too, aligned";
  EXPECT_GT(aligned.frames.back().timestamp_s - aligned.frames.front().timestamp_s, 660.0);
  EXPECT_EQ(result.acceptable, true) << result.quality_reason;
  EXPECT_LT((result.transform.translation() - kCamToTracker.translation()).norm(), 2.0);
  EXPECT_LT(AngleDeg(result.transform, kCamToTracker), 0.3);
  std::cout << "[ measured ] " << tracker_times_.size() << " tracker samples fed, at most "
            << most_kept << " kept, " << capture.Progress().tracker_samples << " at the end\n";
}

TEST_F(HandEyeCaptureTest, BadHandEyeRequestsAreRefused) {
  const CommandReply no_camera = Command(
      R"(<Command Name="StartCapture" Kind="hand-eye" Tool="Reference" Reference="Tracker"/>)");
  EXPECT_FALSE(no_camera.result);
  EXPECT_NE(no_camera.message.find("CameraTool"), std::string::npos) << no_camera.message;
  const CommandReply unknown = Command(
      R"(<Command Name="StartCapture" Kind="hand-eye" Tool="Reference" Reference="Tracker" CameraTool="StylusTags" Camera="CamA"/>)");
  EXPECT_FALSE(unknown.result);
  EXPECT_NE(unknown.message.find("StylusTags"), std::string::npos) << unknown.message;
  EXPECT_FALSE(handler_->capture_running());
}

TEST(HandEyeCaptureKind, NamesRoundTrip) {
  EXPECT_STREQ(ToString(CaptureKind::kHandEye), "hand-eye");
  EXPECT_EQ(CaptureKindFromString("hand-eye"), CaptureKind::kHandEye);
  CaptureSpec spec;
  spec.kind = CaptureKind::kHandEye;
  spec.tool = "Reference";
  spec.reference = "Tracker";
  spec.camera_tool = "";
  spec.camera_frame = "CamA";
  EXPECT_THROW(CalibrationCapture(spec, nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace ostnav::server
