#include "hmd_client/pose_predictor.h"

#include "core/pose_covariance.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <utility>

namespace ostnav {
namespace {

Eigen::Matrix3d RotationExp(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

}  // namespace

PosePredictor::PosePredictor(PosePredictorOptions options) : options_(std::move(options)) {}

void PosePredictor::Reset() {
  history_.clear();
  newest_.reset();
  kalman_ready_ = false;
}

bool PosePredictor::AddSample(const TimedPose& pose) {
  if (newest_ && !(pose.timestamp_s > newest_->timestamp_s)) return false;
  newest_ = pose;
  if (!pose.ok()) {
    history_.clear();
    kalman_ready_ = false;
    return true;
  }
  history_.push_back(pose);
  // Keep the newest sample at least velocity_window_s older than the newest, and nothing older.
  while (history_.size() > 2 &&
         history_.back().timestamp_s - history_[1].timestamp_s >= options_.velocity_window_s) {
    history_.pop_front();
  }
  AddToKalman(pose);
  return true;
}

void PosePredictor::Filter::Predict(double dt, double acceleration_density) {
  Eigen::Matrix<double, 6, 6> f = Eigen::Matrix<double, 6, 6>::Identity();
  f.topRightCorner<3, 3>().diagonal().setConstant(dt);
  const double q = acceleration_density * acceleration_density;
  Eigen::Matrix<double, 6, 6> process = Eigen::Matrix<double, 6, 6>::Zero();
  process.topLeftCorner<3, 3>().diagonal().setConstant(q * dt * dt * dt / 3);
  process.topRightCorner<3, 3>().diagonal().setConstant(q * dt * dt / 2);
  process.bottomLeftCorner<3, 3>().diagonal().setConstant(q * dt * dt / 2);
  process.bottomRightCorner<3, 3>().diagonal().setConstant(q * dt);
  state = f * state;
  covariance = f * covariance * f.transpose() + process;
}

void PosePredictor::Filter::Update(const Eigen::Vector3d& measured, double noise) {
  // H = [I 0]: the innovation covariance is the top-left block plus the measurement noise.
  const Eigen::Matrix3d s =
      covariance.topLeftCorner<3, 3>() + Eigen::Matrix3d::Identity() * (noise * noise);
  const Eigen::Matrix<double, 6, 3> gain = covariance.leftCols<3>() * s.inverse();
  state += gain * (measured - state.head<3>());
  covariance -= gain * covariance.topRows<3>();
  covariance = 0.5 * (covariance + covariance.transpose()).eval();
}

void PosePredictor::AddToKalman(const TimedPose& pose) {
  if (options_.method != PosePredictorOptions::Method::kKalman) return;
  const Eigen::Vector3d position = pose.transform.translation();
  const Eigen::Matrix3d rotation = pose.transform.linear();
  if (!kalman_ready_) {
    // Start at the first sample, at rest, with a wide velocity prior.
    kalman_ready_ = true;
    kalman_time_s_ = pose.timestamp_s;
    kalman_rotation_ = rotation;
    const double p = options_.kalman_position_noise_mm;
    const double a = options_.kalman_angle_noise_rad;
    position_filter_.state << position, Eigen::Vector3d::Zero();
    position_filter_.covariance.setZero();
    position_filter_.covariance.diagonal() << p * p, p * p, p * p, 1e6, 1e6, 1e6;  // (1 m/s)^2
    rotation_filter_.state.setZero();
    rotation_filter_.covariance.setZero();
    rotation_filter_.covariance.diagonal() << a * a, a * a, a * a, 25, 25, 25;  // (5 rad/s)^2
    return;
  }
  const double dt = pose.timestamp_s - kalman_time_s_;
  kalman_time_s_ = pose.timestamp_s;
  position_filter_.Predict(dt, options_.kalman_linear_acceleration_mm_s2);
  position_filter_.Update(position, options_.kalman_position_noise_mm);
  // Orientation: the filter's x is the body-frame error angle of kalman_rotation_. After the
  // prediction it is the rotation accumulated over dt; fold it in, then measure against it.
  rotation_filter_.Predict(dt, options_.kalman_angular_acceleration_rad_s2);
  kalman_rotation_ = kalman_rotation_ * RotationExp(rotation_filter_.state.head<3>());
  rotation_filter_.state.head<3>().setZero();
  const Eigen::Vector3d innovation = ToRotationVector(kalman_rotation_.transpose() * rotation);
  rotation_filter_.Update(innovation, options_.kalman_angle_noise_rad);
  kalman_rotation_ = kalman_rotation_ * RotationExp(rotation_filter_.state.head<3>());
  rotation_filter_.state.head<3>().setZero();
}

Rigid3 PosePredictor::PredictConstantVelocity(double dt) const {
  const TimedPose& newest = history_.back();
  if (history_.size() < 2) return newest.transform;
  const TimedPose& oldest = history_.front();
  const double span = newest.timestamp_s - oldest.timestamp_s;
  const PoseTangent body_twist = Se3Log(oldest.transform.inverse() * newest.transform) / span;
  return newest.transform * Se3Exp(body_twist * dt);
}

Rigid3 PosePredictor::PredictKalman(double dt) const {
  // From the filter's time (the newest sample) forward by dt at the estimated velocities.
  Rigid3 out = Rigid3::Identity();
  out.linear() = kalman_rotation_ * RotationExp(rotation_filter_.state.tail<3>() * dt);
  out.translation() = position_filter_.state.head<3>() + position_filter_.state.tail<3>() * dt;
  return out;
}

std::optional<TimedPose> PosePredictor::Predict(double display_time_s) const {
  if (!newest_) return std::nullopt;
  TimedPose out = *newest_;
  out.timestamp_s = display_time_s;
  if (!newest_->ok()) return out;
  const double ahead = display_time_s - newest_->timestamp_s;
  if (ahead > options_.max_prediction_s) {
    out.status = PoseStatus::kMissing;  // stale: never shown as valid
    return out;
  }
  const double dt = std::clamp(ahead, 0.0, options_.max_extrapolation_s);
  switch (options_.method) {
    case PosePredictorOptions::Method::kOff:
      break;
    case PosePredictorOptions::Method::kConstantVelocity:
      out.transform = PredictConstantVelocity(dt);
      break;
    case PosePredictorOptions::Method::kKalman:
      out.transform = PredictKalman(dt);
      break;
  }
  return out;
}

}  // namespace ostnav
