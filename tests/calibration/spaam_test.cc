// SPAAM: the normalised DLT and its Ceres refinement against a simulated eye with known truth;
// refusals; outliers; the versioned calibration file; the wizard's session logic.

#include "calibration/spaam.h"
#include "calibration/spaam_session.h"
#include "core/config_reader.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>

namespace ostnav {
namespace {

// A plausible OST display (1280x720 per eye, about 40 degrees wide) and an eye about 80 mm from
// the HMD marker, looking along the marker's -y axis.
SimulatedEye TrueEye() {
  SimulatedEye eye;
  eye.K << 1750.0, 0.8, 652.0, 0, 1748.0, 355.0, 0, 0, 1;
  eye.hmd_to_eye =
      FromRotationVector(Eigen::Vector3d(1.65, 0.15, -0.08), Eigen::Vector3d(-31.0, 12.0, 78.0));
  return eye;
}

std::vector<SpaamAlignment> SimulatedAlignments(const SimulatedEye& eye,
                                                const SimulatedSpaamUser::Options& user_options,
                                                unsigned seed, int count = 20) {
  SpaamSessionOptions options;
  options.alignments = count;
  SpaamSession session("left", options);
  SimulatedSpaamUser user(eye, user_options, seed);
  while (const auto target = session.CurrentTarget()) session.Accept(user.Align(*target));
  return session.alignments();
}

// Overlay error at a target: the estimated matrix draws the target at pixel p; the true eye sees
// p along a ray; the error is the distance from the target to that ray at the target's depth.
double OverlayErrorMm(const SimulatedEye& eye, const SpaamMatrix& estimate,
                      const Eigen::Vector3d& target_in_hmd) {
  const Eigen::Vector2d drawn = (estimate * target_in_hmd.homogeneous()).hnormalized();
  const Eigen::Vector3d target_in_eye = eye.hmd_to_eye * target_in_hmd;
  const Eigen::Vector3d seen = target_in_eye.z() * (eye.K.inverse() * drawn.homogeneous());
  return (seen - target_in_eye).norm();
}

// Targets 300-600 mm from the eye, anywhere on the display.
std::vector<Eigen::Vector3d> Targets(const SimulatedEye& eye, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1279), v(0, 719), depth(300, 600);
  std::vector<Eigen::Vector3d> targets;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d in_eye =
        depth(rng) * (eye.K.inverse() * Eigen::Vector3d(u(rng), v(rng), 1));
    targets.push_back(eye.hmd_to_eye.inverse() * in_eye);
  }
  return targets;
}

double Percentile(std::vector<double> values, double fraction) {
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(fraction * (values.size() - 1))];
}

TEST(Spaam, NoiselessAlignmentsGiveTheTrueMatrix) {
  const SimulatedEye eye = TrueEye();
  const auto alignments = SimulatedAlignments(eye, {0.0, 0.1, 0.0}, 1);
  const SpaamResult result = SolveSpaam(alignments);
  EXPECT_LT((result.matrix - eye.Matrix()).norm() / eye.Matrix().norm(), 1e-9);
  EXPECT_LT((result.dlt_matrix - eye.Matrix()).norm() / eye.Matrix().norm(), 1e-9);
  EXPECT_LT(result.rms_px, 1e-6);
  EXPECT_EQ(result.outlier_count, 0);
  EXPECT_EQ(result.residual_px.size(), alignments.size());
}

// The accuracy claim: 2 px pointing noise (per axis), 20 alignments spread in depth
// (250/400/550 mm +-10 %), tracker noise of a Vicra (0.25 mm per axis): overlay error at targets
// 0.3-0.6 m away under 2 mm. 200 seeded trials x 100 targets.
TEST(Spaam, OverlayErrorUnderTwoMillimetresWithTwoPixelNoise) {
  const SimulatedEye eye = TrueEye();
  const auto targets = Targets(eye, 100, 99);
  std::vector<double> refined_errors, dlt_errors, trial_means;
  int refined_better_trials = 0;
  const int trials = 200;
  for (int trial = 0; trial < trials; ++trial) {
    const auto alignments = SimulatedAlignments(eye, {2.0, 0.1, 0.25}, 1000 + trial);
    const SpaamResult result = SolveSpaam(alignments);
    ASSERT_TRUE(result.refined);
    // Ceres minimises the reprojection error the DLT only approximates: never worse on the data.
    EXPECT_LE(result.rms_px, result.dlt_rms_px + 1e-9);
    double refined_sum = 0, dlt_sum = 0;
    for (const Eigen::Vector3d& target : targets) {
      refined_errors.push_back(OverlayErrorMm(eye, result.matrix, target));
      dlt_errors.push_back(OverlayErrorMm(eye, result.dlt_matrix, target));
      refined_sum += refined_errors.back();
      dlt_sum += dlt_errors.back();
    }
    trial_means.push_back(refined_sum / targets.size());
    if (refined_sum < dlt_sum) ++refined_better_trials;
  }
  const auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / v.size();
  };
  std::cout << "SPAAM overlay error (mm) over " << trials << " trials x " << targets.size()
            << " targets: refined mean " << mean(refined_errors) << ", median "
            << Percentile(refined_errors, 0.5) << ", p95 " << Percentile(refined_errors, 0.95)
            << ", p99 " << Percentile(refined_errors, 0.99) << ", max "
            << Percentile(refined_errors, 1.0) << "; DLT mean " << mean(dlt_errors) << ", p95 "
            << Percentile(dlt_errors, 0.95) << "; worst trial mean " << Percentile(trial_means, 1.0)
            << "; refinement better in " << refined_better_trials << " of " << trials
            << " trials\n";
  EXPECT_LT(Percentile(refined_errors, 0.99), 2.0);
  EXPECT_LT(Percentile(trial_means, 1.0), 2.0);
  EXPECT_LE(mean(refined_errors), mean(dlt_errors));
}

TEST(Spaam, TooFewAlignmentsAreRefused) {
  const auto alignments = SimulatedAlignments(TrueEye(), {2.0, 0.1, 0.0}, 5, 6);
  const std::vector<SpaamAlignment> five(alignments.begin(), alignments.begin() + 5);
  try {
    SolveSpaam(five);
    FAIL() << "5 alignments accepted";
  } catch (const RefusedInput& e) {
    EXPECT_NE(std::string(e.what()).find("at least 6"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(SolveSpaam(alignments));
}

TEST(Spaam, AllAtOneDepthIsRefused) {
  SpaamSessionOptions options;
  options.suggested_depths_mm = {400.0};
  SpaamSession session("right", options);
  SimulatedSpaamUser user(TrueEye(), {2.0, 0.0, 0.0}, 3);
  while (const auto target = session.CurrentTarget()) session.Accept(user.Align(*target));
  try {
    session.Solve();
    FAIL() << "coplanar alignments accepted";
  } catch (const RefusedInput& e) {
    EXPECT_NE(std::string(e.what()).find("one plane"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("depth"), std::string::npos) << e.what();
  }
}

TEST(Spaam, CollinearScreenPointsAreRefused) {
  const SimulatedEye eye = TrueEye();
  SimulatedSpaamUser user(eye, {0.0, 0.1, 0.0}, 4);
  std::vector<SpaamAlignment> alignments;
  for (int i = 0; i < 12; ++i) {
    const SpaamTarget target{i, Eigen::Vector2d(100.0 + 90 * i, 360.0), 250.0 + 30 * i};
    alignments.push_back({user.Align(target), target.pixel});
  }
  try {
    SolveSpaam(alignments);
    FAIL() << "collinear crosshairs accepted";
  } catch (const RefusedInput& e) {
    EXPECT_NE(std::string(e.what()).find("one line"), std::string::npos) << e.what();
  }
}

TEST(Spaam, NonFiniteInputIsRefused) {
  auto alignments = SimulatedAlignments(TrueEye(), {2.0, 0.1, 0.0}, 6);
  alignments[3].pixel.x() = std::nan("");
  EXPECT_THROW(SolveSpaam(alignments), RefusedInput);
}

TEST(Spaam, OutlierIsFlaggedAndCanBeExcluded) {
  const SimulatedEye eye = TrueEye();
  auto alignments = SimulatedAlignments(eye, {1.0, 0.1, 0.0}, 8);
  alignments[7].pixel += Eigen::Vector2d(45.0, -30.0);  // the user confirmed too early
  const SpaamResult flagged = SolveSpaam(alignments);
  EXPECT_TRUE(flagged.outlier[7]);
  // The outlier drags the least-squares fit, so a neighbour may be flagged with it.
  EXPECT_GE(flagged.outlier_count, 1);
  EXPECT_LE(flagged.outlier_count, 2);
  SpaamOptions exclude;
  exclude.exclude_outliers = true;
  const SpaamResult cleaned = SolveSpaam(alignments, exclude);
  EXPECT_EQ(cleaned.used_alignments, 20 - flagged.outlier_count);
  EXPECT_TRUE(cleaned.outlier[7]);
  EXPECT_LT(cleaned.rms_px, 2.5);
  EXPECT_GT(cleaned.residual_px[7], 30.0);  // still reported against the cleaned matrix
  // A robust loss also pulls the matrix back towards the truth.
  SpaamOptions huber;
  huber.huber_loss_px = 2.0;
  const SpaamResult robust = SolveSpaam(alignments, huber);
  const Eigen::Vector3d target = Targets(eye, 1, 5)[0];
  EXPECT_LT(OverlayErrorMm(eye, robust.matrix, target),
            OverlayErrorMm(eye, flagged.matrix, target));
}

TEST(SpaamCalibrationFile, RoundTripKeepsThePreviousVersion) {
  const auto dir = std::filesystem::path(testing::TempDir()) / "spaam_file_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto alignments = SimulatedAlignments(TrueEye(), {2.0, 0.1, 0.0}, 9);
  SpaamSessionOptions options;
  SpaamSession session("left", options);
  for (const SpaamAlignment& a : alignments) session.Accept(a.point_in_hmd);
  const SpaamCalibration saved = session.Calibration(session.Solve());
  const auto path = dir / "left_eye.json";
  EXPECT_FALSE(SaveSpaamCalibration(path, saved).has_value());
  const SpaamCalibration loaded = LoadSpaamCalibration(path);
  EXPECT_EQ(loaded.eye, "left");
  EXPECT_EQ(loaded.width, 1280);
  EXPECT_EQ(loaded.height, 720);
  EXPECT_EQ(loaded.matrix, saved.matrix);  // shortest round-trip numbers: exact
  EXPECT_EQ(loaded.rms_px, saved.rms_px);
  EXPECT_EQ(loaded.alignments, 20);
  const auto previous = SaveSpaamCalibration(path, saved);
  ASSERT_TRUE(previous.has_value());
  EXPECT_TRUE(std::filesystem::exists(*previous));
}

TEST(SpaamCalibrationFile, MalformedFilesNameTheField) {
  const auto dir = std::filesystem::path(testing::TempDir()) / "spaam_bad_file_test";
  std::filesystem::create_directories(dir);
  SpaamCalibration c;
  c.eye = "right";
  c.width = 1280;
  c.height = 720;
  c.matrix = TrueEye().Matrix();
  const std::string good = FormatSpaamCalibration(c);
  const auto expect_error = [&](std::string text, const std::string& field) {
    const auto path = dir / "bad.json";
    std::ofstream(path) << text;
    try {
      LoadSpaamCalibration(path);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field_path(), field) << e.what();
    }
  };
  const auto replaced = [&](const std::string& from, const std::string& to) {
    std::string text = good;
    text.replace(text.find(from), from.size(), to);
    return text;
  };
  expect_error(replaced("\"version\": 1", "\"version\": 2"), "version");
  expect_error(replaced("\"eye\": \"right\"", "\"eye\": \"middle\""), "eye");
  expect_error(replaced("\"width\": 1280", "\"width\": 0"), "width");
  expect_error(replaced("\"matrix\": [", "\"matrix\": [1, "), "matrix");
  expect_error(replaced("\"alignments\"", "\"extra\": 1, \"alignments\""), "extra");
  expect_error(replaced("\"rms_px\"", "\"rms\""), "rms_px");
}

TEST(SpaamSession, TargetsSpreadOverTheScreenAndDepths) {
  SpaamSessionOptions options;
  const auto targets = SpaamTargets(options);
  ASSERT_EQ(targets.size(), 20u);
  double min_u = 1e9, max_u = -1e9, min_v = 1e9, max_v = -1e9;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    min_u = std::min(min_u, targets[i].pixel.x());
    max_u = std::max(max_u, targets[i].pixel.x());
    min_v = std::min(min_v, targets[i].pixel.y());
    max_v = std::max(max_v, targets[i].pixel.y());
    for (std::size_t j = 0; j < i; ++j)
      EXPECT_GT((targets[i].pixel - targets[j].pixel).norm(), 50.0);
    EXPECT_EQ(targets[i].suggested_depth_mm, options.suggested_depths_mm[i % 3]);
  }
  EXPECT_GT(max_u - min_u, 0.7 * 1280);
  EXPECT_GT(max_v - min_v, 0.7 * 720);
  EXPECT_GE(min_u, 0.1 * 1280);
  EXPECT_LE(max_v, 0.9 * 720);
  options.alignments = 5;
  EXPECT_THROW(SpaamTargets(options), RefusedInput);
}

TEST(SpaamSession, AcceptsLivePosesOnlyWhenTrackedAndSimultaneous) {
  SpaamSession session("left", SpaamSessionOptions{});
  const Rigid3 hmd_to_tracker = FromRotationVector({0.2, -0.4, 1.1}, {100, -50, -1500});
  const Eigen::Vector3d tip_in_hmd(12, -300, 40);
  TimedPose hmd{hmd_to_tracker, PoseStatus::kOk, 10.0, std::nullopt};
  TimedPose tip{Rigid3(Eigen::Translation3d(hmd_to_tracker * tip_in_hmd)), PoseStatus::kOk, 10.005,
                std::nullopt};
  EXPECT_DOUBLE_EQ(session.progress(), 0.0);
  session.Accept(tip, hmd);
  ASSERT_EQ(session.accepted(), 1);
  EXPECT_LT((session.alignments()[0].point_in_hmd - tip_in_hmd).norm(), 1e-9);
  EXPECT_EQ(session.alignments()[0].pixel, session.targets()[0].pixel);
  EXPECT_EQ(session.CurrentTarget()->index, 1);

  TimedPose missing = hmd;
  missing.status = PoseStatus::kMissing;
  EXPECT_THROW(session.Accept(tip, missing), RefusedInput);
  TimedPose late = tip;
  late.timestamp_s = 10.5;
  EXPECT_THROW(session.Accept(late, hmd), RefusedInput);
  EXPECT_EQ(session.accepted(), 1);  // refusals record nothing

  EXPECT_TRUE(session.Undo());
  EXPECT_FALSE(session.Undo());
  EXPECT_FALSE(session.CanSolve());
  for (int i = 0; i < 20; ++i) session.Accept(Eigen::Vector3d(i, 2 * i, 300 + i));
  EXPECT_FALSE(session.CurrentTarget().has_value());
  EXPECT_DOUBLE_EQ(session.progress(), 1.0);
  EXPECT_THROW(session.Accept(Eigen::Vector3d(1, 2, 3)), RefusedInput);
  EXPECT_THROW(SpaamSession("centre", SpaamSessionOptions{}), std::invalid_argument);
}

}  // namespace
}  // namespace ostnav
