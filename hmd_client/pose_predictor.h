#pragma once
// Predicts a tracked pose to the time its frame will be on the display, so the overlay does not
// lag behind a moving head or instrument.
//
// Methods:
// - kOff: the newest sample as it is.
// - kConstantVelocity: the body twist over the recent interval,
//     xi = Log(T_old^-1 T_new) / (t_new - t_old),   T(t) = T_new Exp(xi (t - t_new)),
//   a constant-velocity screw motion on SE(3). T_old is the newest sample at least
//   velocity_window_s older than T_new (a longer baseline averages the tracker's noise).
// - kKalman: a constant-velocity Kalman filter per sample (white-noise acceleration model) on
//   the position and, as an error state about the current estimate, on the orientation; its
//   state is predicted forward the same way.
//
// Honesty rules: the prediction has the newest sample's status; a sample that is not OK clears
// the history (nothing is extrapolated across a loss); a prediction further than
// max_prediction_s past the newest sample is not OK (kMissing: the pose is stale), and the
// extrapolation itself never exceeds max_extrapolation_s.

#include "core/timed_pose.h"

#include <Eigen/Core>

#include <deque>
#include <optional>

namespace ostnav {

struct PosePredictorOptions {
  enum class Method { kOff, kConstantVelocity, kKalman };
  Method method = Method::kConstantVelocity;
  double velocity_window_s = 0.03;
  double max_extrapolation_s = 0.1;  // longer predictions are clamped to this
  double max_prediction_s = 0.25;    // beyond this past the newest sample: stale, kMissing
  // Kalman: white acceleration spectral densities and measurement noise (standard deviations).
  double kalman_linear_acceleration_mm_s2 = 200.0;  // sqrt(q) in mm/s^2/sqrt(Hz)
  double kalman_angular_acceleration_rad_s2 = 3.0;  // sqrt(q) in rad/s^2/sqrt(Hz)
  double kalman_position_noise_mm = 0.25;
  double kalman_angle_noise_rad = 0.002;
};

class PosePredictor {
 public:
  explicit PosePredictor(PosePredictorOptions options = {});

  // Samples must come in time order; an older or equal timestamp than the newest is ignored
  // (returns false). A sample that is not OK clears the history and is remembered as the newest.
  bool AddSample(const TimedPose& pose);
  void Reset();

  // The pose at display_time_s (same clock as the samples), stamped with that time. nullopt
  // before the first sample. Covariance: the newest sample's, unchanged.
  std::optional<TimedPose> Predict(double display_time_s) const;

  const PosePredictorOptions& options() const { return options_; }

 private:
  // One 6-state constant-velocity filter: [x (3); v (3)].
  struct Filter {
    Eigen::Matrix<double, 6, 1> state = Eigen::Matrix<double, 6, 1>::Zero();
    Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();
    void Predict(double dt, double acceleration_density);
    // Measurement of x with standard deviation `noise` per axis.
    void Update(const Eigen::Vector3d& measured, double noise);
  };

  void AddToKalman(const TimedPose& pose);
  Rigid3 PredictConstantVelocity(double dt) const;
  Rigid3 PredictKalman(double dt) const;

  PosePredictorOptions options_;
  std::deque<TimedPose> history_;  // OK samples, newest at the back, spanning the window
  std::optional<TimedPose> newest_;
  // Kalman state: orientation estimate plus the filters (rotation filter x is the error angle,
  // folded into `kalman_rotation_` after each update, so it stays near zero).
  bool kalman_ready_ = false;
  double kalman_time_s_ = 0;
  Eigen::Matrix3d kalman_rotation_ = Eigen::Matrix3d::Identity();
  Filter position_filter_;
  Filter rotation_filter_;
};

}  // namespace ostnav
