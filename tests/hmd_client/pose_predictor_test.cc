// Pose prediction: exact for a constant screw motion, honest about losses and staleness, and
// with a moving head and a 20 ms pipeline delay it reduces the overlay error.

#include "hmd_client/pose_predictor.h"

#include "core/pose_covariance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

namespace ostnav {
namespace {

constexpr double kPi = 3.14159265358979323846;

TimedPose Sample(const Rigid3& transform, double t) {
  return TimedPose{transform, PoseStatus::kOk, t, std::nullopt};
}

TEST(PosePredictor, ConstantScrewMotionIsPredictedExactly) {
  PoseTangent twist;
  twist << 0.8, -0.3, 0.5, 120, -40, 60;  // rad/s, mm/s (body frame)
  const Rigid3 start = FromRotationVector({0.1, 0.2, 0.3}, {10, 20, -1000});
  PosePredictor predictor;
  for (int i = 0; i <= 10; ++i) {
    const double t = i / 60.0;
    predictor.AddSample(Sample(start * Se3Exp(twist * t), t));
  }
  const double display = 10 / 60.0 + 0.02;
  const auto predicted = predictor.Predict(display);
  ASSERT_TRUE(predicted && predicted->ok());
  const Rigid3 truth = start * Se3Exp(twist * display);
  EXPECT_LT((predicted->transform.matrix() - truth.matrix()).norm(), 1e-9);
  EXPECT_EQ(predicted->timestamp_s, display);
}

TEST(PosePredictor, LossClearsHistoryAndStalenessIsNotOk) {
  PosePredictor predictor;
  EXPECT_FALSE(predictor.Predict(1.0).has_value());
  predictor.AddSample(Sample(Rigid3(Eigen::Translation3d(0, 0, 0)), 0.0));
  predictor.AddSample(Sample(Rigid3(Eigen::Translation3d(10, 0, 0)), 0.1));
  EXPECT_FALSE(predictor.AddSample(Sample(Rigid3::Identity(), 0.05)));  // out of order
  EXPECT_NEAR(predictor.Predict(0.15)->transform.translation().x(), 15.0, 1e-9);
  // Stale: too far past the newest sample.
  EXPECT_EQ(predictor.Predict(0.1 + 0.3)->status, PoseStatus::kMissing);
  // A loss: the prediction says so, and the next OK sample starts afresh (no velocity across it).
  TimedPose lost = Sample(Rigid3::Identity(), 0.2);
  lost.status = PoseStatus::kMissing;
  predictor.AddSample(lost);
  EXPECT_EQ(predictor.Predict(0.21)->status, PoseStatus::kMissing);
  predictor.AddSample(Sample(Rigid3(Eigen::Translation3d(50, 0, 0)), 0.3));
  const auto after = predictor.Predict(0.32);
  EXPECT_TRUE(after->ok());
  EXPECT_NEAR(after->transform.translation().x(), 50.0, 1e-12);
  // Off: the newest sample as it is.
  PosePredictorOptions off;
  off.method = PosePredictorOptions::Method::kOff;
  PosePredictor plain(off);
  plain.AddSample(Sample(Rigid3(Eigen::Translation3d(0, 0, 0)), 0.0));
  plain.AddSample(Sample(Rigid3(Eigen::Translation3d(10, 0, 0)), 0.1));
  EXPECT_NEAR(plain.Predict(0.12)->transform.translation().x(), 10.0, 1e-12);
}

// A head turning and nodding (yaw 20 deg at 0.5 Hz: up to 63 deg/s; pitch 8 deg at 0.8 Hz;
// 30 mm sway at 0.4 Hz), tracked at 60 Hz with 0.25 mm and 0.1 deg noise per axis.
Rigid3 HeadToTracker(double t) {
  const double yaw = RadiansFromDegrees(20) * std::sin(2 * kPi * 0.5 * t);
  const double pitch = RadiansFromDegrees(8) * std::sin(2 * kPi * 0.8 * t + 1.0);
  const Eigen::Vector3d sway(30 * std::sin(2 * kPi * 0.4 * t), 10 * std::sin(2 * kPi * 0.3 * t),
                             -1200);
  Rigid3 pose = Rigid3::Identity();
  pose.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  pose.translation() = sway;
  return pose;
}

double OverlayRmsMm(const PosePredictorOptions& options, double delay_s) {
  std::mt19937 rng(7);
  std::normal_distribution<double> position_noise(0.0, 0.25);
  std::normal_distribution<double> angle_noise(0.0, RadiansFromDegrees(0.1));
  PosePredictor predictor(options);
  // A target 500 mm in front of the head at rest, fixed in the tracker frame.
  const Eigen::Vector3d target_in_tracker = HeadToTracker(0) * Eigen::Vector3d(0, 0, 500);
  double sum = 0;
  int count = 0;
  for (int i = 0; i < 600; ++i) {  // 10 s
    const double t = i / 60.0;
    const Rigid3 noise =
        FromRotationVector({angle_noise(rng), angle_noise(rng), angle_noise(rng)},
                           {position_noise(rng), position_noise(rng), position_noise(rng)});
    predictor.AddSample(Sample(noise * HeadToTracker(t), t));
    if (i < 30) continue;  // let the Kalman filter settle
    const auto predicted = predictor.Predict(t + delay_s);
    const Eigen::Vector3d drawn = predicted->transform.inverse() * target_in_tracker;
    const Eigen::Vector3d truth = HeadToTracker(t + delay_s).inverse() * target_in_tracker;
    sum += (drawn - truth).squaredNorm();
    ++count;
  }
  return std::sqrt(sum / count);
}

TEST(PosePredictor, PredictionReducesOverlayErrorOfAMovingHead) {
  PosePredictorOptions off;
  off.method = PosePredictorOptions::Method::kOff;
  PosePredictorOptions constant_velocity;
  PosePredictorOptions kalman;
  kalman.method = PosePredictorOptions::Method::kKalman;
  const double delay = 0.020;
  const double error_off = OverlayRmsMm(off, delay);
  const double error_cv = OverlayRmsMm(constant_velocity, delay);
  const double error_kalman = OverlayRmsMm(kalman, delay);
  std::cout << "overlay RMS at 500 mm with a 20 ms delay: no prediction " << error_off
            << " mm, constant velocity " << error_cv << " mm (" << error_cv / error_off
            << "x), Kalman " << error_kalman << " mm (" << error_kalman / error_off << "x)\n";
  EXPECT_LT(error_cv, 0.6 * error_off);
  EXPECT_LT(error_kalman, 0.6 * error_off);
}

}  // namespace
}  // namespace ostnav
