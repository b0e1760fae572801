#include "calibration/hand_eye.h"

#include "calibration/rig_calibration.h"
#include "core/refused_input.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <opencv2/calib3d.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace ostnav::calibration {
namespace {

// Rotations this small say nothing about an axis.
constexpr double kMinAxisMotionDeg = 5;
// The degeneracy check looks at most this many poses (every pair of them).
constexpr std::size_t kMaxPosesChecked = 150;

cv::Mat Rotation(const Rigid3& t) {
  cv::Mat m(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m.at<double>(i, j) = t.linear()(i, j);
  return m;
}
cv::Mat Translation(const Rigid3& t) {
  cv::Mat m(3, 1, CV_64F);
  for (int i = 0; i < 3; ++i) m.at<double>(i) = t.translation()(i);
  return m;
}
Rigid3 FromCv(const cv::Mat& r, const cv::Mat& t) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = r.at<double>(i, j);
    m(i, 3) = t.at<double>(i);
  }
  return FromMatrix(m, 1e-6);
}

std::array<double, 6> ToParameters(const Rigid3& t) {
  const Eigen::AngleAxisd aa(t.linear());
  const Eigen::Vector3d r = aa.axis() * aa.angle();
  return {r.x(), r.y(), r.z(), t.translation().x(), t.translation().y(), t.translation().z()};
}
Rigid3 FromParameters(const std::array<double, 6>& p) {
  return FromRotationVector(Eigen::Vector3d(p[0], p[1], p[2]), Eigen::Vector3d(p[3], p[4], p[5]));
}

std::string OneDecimal(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f", value);
  return text;
}

// Rotation range and axis spread of the poses' relative rotations, in the markers frame.
void CheckMotion(const std::vector<HandEyePose>& poses, const HandEyeOptions& options,
                 HandEyeResult& result) {
  if (static_cast<int>(poses.size()) < options.min_poses)
    throw RefusedInput("hand-eye: " + std::to_string(poses.size()) + " poses, at least " +
                       std::to_string(options.min_poses) + " needed");
  std::vector<std::size_t> picked;
  const std::size_t step = std::max<std::size_t>(1, poses.size() / kMaxPosesChecked);
  for (std::size_t i = 0; i < poses.size(); i += step) picked.push_back(i);
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  int axes = 0;
  for (std::size_t a = 0; a < picked.size(); ++a)
    for (std::size_t b = a + 1; b < picked.size(); ++b) {
      const Eigen::Matrix3d motion = poses[picked[a]].markers_to_tracker.linear().transpose() *
                                     poses[picked[b]].markers_to_tracker.linear();
      const Eigen::AngleAxisd aa(motion);
      const double angle_deg = DegreesFromRadians(aa.angle());
      result.rotation_range_deg = std::max(result.rotation_range_deg, angle_deg);
      if (angle_deg < kMinAxisMotionDeg) continue;
      scatter += aa.axis() * aa.axis().transpose();
      ++axes;
    }
  if (axes > 0) {
    const Eigen::Vector3d eigen =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvalues();  // ascending
    result.axis_spread_deg =
        DegreesFromRadians(std::atan(std::sqrt(std::max(0.0, eigen(1)) / eigen(2))));
  }
  if (result.rotation_range_deg < options.min_rotation_deg)
    throw RefusedInput("hand-eye: the body turns by at most " +
                       OneDecimal(result.rotation_range_deg) + " degrees between poses, at least " +
                       OneDecimal(options.min_rotation_deg) +
                       " needed: tilt and turn it in front of both trackers");
  if (result.axis_spread_deg < options.min_axis_spread_deg)
    throw RefusedInput("hand-eye: the body turns about one axis only (axis spread " +
                       OneDecimal(result.axis_spread_deg) + " degrees, at least " +
                       OneDecimal(options.min_axis_spread_deg) +
                       " needed), which leaves the offset along that axis unknown: turn it about "
                       "two different axes");
}

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// The discrepancy between A_i X and Y B_i in the camera's axes: the rotation that takes Y B_i
// onto A_i X (a left perturbation of the camera's pose, angle-axis, rad), then the difference of
// the two tags' origins (mm), multiplied by `whitening` (the inverse Cholesky factor of their
// covariance). In the camera's axes the camera's noise, the larger one, has the same shape at
// every pose: its rotation about the camera moves the tags across the view, its depth is the
// least certain, and the covariance estimated from the data (below) holds both.
struct HandEyeResidual {
  HandEyeResidual(const HandEyePose& pose, const Matrix6d& whitening) : whitening_(whitening) {
    const Eigen::Quaterniond qa(pose.markers_to_tracker.linear());
    const Eigen::Quaterniond qb(pose.tags_to_camera.linear());
    qa_ = {qa.w(), qa.x(), qa.y(), qa.z()};
    qb_conj_ = {qb.w(), -qb.x(), -qb.y(), -qb.z()};
    ra_ = pose.markers_to_tracker.linear();
    ta_ = pose.markers_to_tracker.translation();
    tb_ = pose.tags_to_camera.translation();
  }

  // x: TagsToMarkers, y: CameraToTracker (angle-axis, translation).
  template <typename T>
  bool operator()(const T* x, const T* y, T* residual) const {
    T qx[4], qy[4], qa[4], qb_conj[4], qax[4], qaxb[4], qy_conj[4], qe[4];
    ceres::AngleAxisToQuaternion(x, qx);
    ceres::AngleAxisToQuaternion(y, qy);
    for (int i = 0; i < 4; ++i) {
      qa[i] = T(qa_[i]);
      qb_conj[i] = T(qb_conj_[i]);
    }
    qy_conj[0] = qy[0];
    for (int i = 1; i < 4; ++i) qy_conj[i] = -qy[i];
    // Y^-1 (A X) B^-1 Y^-1 Y = Y^-1 A X B^-1: the left error of Y B, in the camera's axes.
    ceres::QuaternionProduct(qa, qx, qax);
    ceres::QuaternionProduct(qax, qb_conj, qaxb);
    ceres::QuaternionProduct(qy_conj, qaxb, qe);
    T raw[6];
    ceres::QuaternionToAngleAxis(qe, raw);

    // Translations of A X and Y B in the tracker frame, their difference in the camera's axes.
    T t_left[3], t_right[3], tb[3] = {T(tb_.x()), T(tb_.y()), T(tb_.z())};
    for (int i = 0; i < 3; ++i)
      t_left[i] = T(ra_(i, 0)) * x[3] + T(ra_(i, 1)) * x[4] + T(ra_(i, 2)) * x[5] + T(ta_(i));
    ceres::AngleAxisRotatePoint(y, tb, t_right);
    T difference[3], y_inverse[3] = {-y[0], -y[1], -y[2]};
    for (int i = 0; i < 3; ++i) difference[i] = t_left[i] - (t_right[i] + y[3 + i]);
    ceres::AngleAxisRotatePoint(y_inverse, difference, raw + 3);

    for (int i = 0; i < 6; ++i) {
      residual[i] = T(0);
      for (int j = 0; j <= i; ++j) residual[i] += T(whitening_(i, j)) * raw[j];
    }
    return true;
  }

  std::array<double, 4> qa_, qb_conj_;
  Eigen::Matrix3d ra_;
  Eigen::Vector3d ta_, tb_;
  Matrix6d whitening_;  // lower triangular
};

// Every pose's residual before whitening, at the unknowns x and y.
std::vector<Vector6d> RawResiduals(const std::vector<HandEyePose>& poses,
                                   const std::array<double, 6>& x, const std::array<double, 6>& y) {
  std::vector<Vector6d> residuals;
  for (const HandEyePose& pose : poses) {
    const HandEyeResidual residual(pose, Matrix6d::Identity());
    Vector6d r;
    residual(x.data(), y.data(), r.data());
    residuals.push_back(r);
  }
  return residuals;
}

// The noise floor of each residual component (rad, mm), so exact data whitens finitely.
Vector6d NoiseFloor(const HandEyeOptions& options) {
  Vector6d floor;
  floor << Eigen::Vector3d::Constant(RadiansFromDegrees(options.min_rotation_noise_deg)),
      Eigen::Vector3d::Constant(options.min_translation_noise_mm);
  return floor;
}

// A diagonal covariance from the median absolute residual of each component (1.4826 MAD: the
// standard deviation for normal noise, unmoved by a minority of outliers).
Matrix6d MedianCovariance(const std::vector<Vector6d>& residuals, const Vector6d& floor) {
  Vector6d variance;
  std::vector<double> magnitudes(residuals.size());
  for (int k = 0; k < 6; ++k) {
    for (std::size_t i = 0; i < residuals.size(); ++i) magnitudes[i] = std::abs(residuals[i](k));
    std::nth_element(magnitudes.begin(), magnitudes.begin() + magnitudes.size() / 2,
                     magnitudes.end());
    const double sd = 1.4826 * magnitudes[magnitudes.size() / 2];
    variance(k) = sd * sd + floor(k) * floor(k);
  }
  return variance.asDiagonal();
}

double Mahalanobis(const Vector6d& r, const Eigen::LLT<Matrix6d>& covariance) {
  return std::sqrt(r.dot(covariance.solve(r)));
}

// The covariance of the inliers' residuals (those within `threshold` of it), from `start` and
// refined a few times. With few poses the full matrix is shrunk towards its diagonal: 21
// numbers from a dozen poses would whiten by their own noise.
Matrix6d InlierCovariance(const std::vector<Vector6d>& residuals, Matrix6d covariance,
                          const Vector6d& floor, double threshold) {
  constexpr int kIterations = 3;
  constexpr double kShrinkPoses = 10;
  for (int iteration = 0; iteration < kIterations; ++iteration) {
    const Eigen::LLT<Matrix6d> llt(covariance);
    Matrix6d sum = Matrix6d::Zero();
    int inliers = 0;
    for (const Vector6d& r : residuals) {
      if (Mahalanobis(r, llt) > threshold) continue;
      sum += r * r.transpose();
      ++inliers;
    }
    if (inliers < 2) break;
    const Matrix6d full = sum / inliers;
    const double weight = inliers / (inliers + kShrinkPoses);
    covariance = weight * full + (1 - weight) * Matrix6d(full.diagonal().asDiagonal());
    covariance.diagonal() += floor.cwiseProduct(floor);
  }
  return covariance;
}

// The inverse of the covariance's Cholesky factor: whitened residuals have unit covariance.
Matrix6d Whitening(const Matrix6d& covariance) {
  const Matrix6d l = Eigen::LLT<Matrix6d>(covariance).matrixL();
  return l.triangularView<Eigen::Lower>().solve(Matrix6d::Identity());
}

void Refine(const std::vector<HandEyePose>& poses, const std::vector<bool>& use,
            const Matrix6d& whitening, const HandEyeOptions& options, bool robust,
            std::array<double, 6>& x, std::array<double, 6>& y) {
  ceres::Problem problem;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (!use[i]) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<HandEyeResidual, 6, 6, 6>(
                                 new HandEyeResidual(poses[i], whitening)),
                             robust ? new ceres::CauchyLoss(options.cauchy_scale) : nullptr,
                             x.data(), y.data());
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = 100;
  solver.function_tolerance = 1e-12;
  solver.parameter_tolerance = 1e-12;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
}

}  // namespace

HandEyeResult CalibrateHandEye(const std::vector<HandEyePose>& poses,
                               const HandEyeOptions& options) {
  HandEyeResult result;
  CheckMotion(poses, options, result);

  // Closed form. OpenCV's names: cTw * wTb = cTg * gTb with c = Tracker, w = Markers,
  // b = Tags, g = Camera.
  std::vector<cv::Mat> r_world2cam, t_world2cam, r_base2gripper, t_base2gripper;
  for (const HandEyePose& pose : poses) {
    r_world2cam.push_back(Rotation(pose.markers_to_tracker));
    t_world2cam.push_back(Translation(pose.markers_to_tracker));
    r_base2gripper.push_back(Rotation(pose.tags_to_camera));
    t_base2gripper.push_back(Translation(pose.tags_to_camera));
  }
  cv::Mat r_base2world, t_base2world, r_gripper2cam, t_gripper2cam;
  cv::calibrateRobotWorldHandEye(r_world2cam, t_world2cam, r_base2gripper, t_base2gripper,
                                 r_base2world, t_base2world, r_gripper2cam, t_gripper2cam,
                                 cv::CALIB_ROBOT_WORLD_HAND_EYE_SHAH);
  result.closed_form_tags_to_markers = FromCv(r_base2world, t_base2world);
  result.closed_form_camera_to_tracker = FromCv(r_gripper2cam, t_gripper2cam);
  result.tags_to_markers = result.closed_form_tags_to_markers;
  result.camera_to_tracker = result.closed_form_camera_to_tracker;
  result.outlier.assign(poses.size(), false);

  if (options.refine) {
    // The residuals are weighted by the noise the data shows, not by assumed sigmas: a wrong
    // balance of rotation and translation (radians against millimetres) pulls the solution
    // away from the closed form's and flags clean pairs as outliers.
    const Vector6d floor = NoiseFloor(options);
    std::array<double, 6> x = ToParameters(result.tags_to_markers);
    std::array<double, 6> y = ToParameters(result.camera_to_tracker);
    std::vector<bool> use(poses.size(), true);
    // 1. Robust (Cauchy) from the closed form, weighted by the median residuals.
    Refine(poses, use, Whitening(MedianCovariance(RawResiduals(poses, x, y), floor)), options,
           /*robust=*/true, x, y);
    // 2. The inliers' covariance there, then least squares over the inliers, for the
    //    efficiency the robust loss gives up.
    std::vector<Vector6d> residuals = RawResiduals(poses, x, y);
    Matrix6d covariance = InlierCovariance(residuals, MedianCovariance(residuals, floor), floor,
                                           options.outlier_threshold);
    Eigen::LLT<Matrix6d> llt(covariance);
    int inliers = 0;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      use[i] = Mahalanobis(residuals[i], llt) <= options.outlier_threshold;
      inliers += use[i] ? 1 : 0;
    }
    if (inliers >= options.min_poses) {
      Refine(poses, use, Whitening(covariance), options, /*robust=*/false, x, y);
      residuals = RawResiduals(poses, x, y);
      covariance = InlierCovariance(residuals, covariance, floor, options.outlier_threshold);
      llt.compute(covariance);
    }
    for (std::size_t i = 0; i < poses.size(); ++i)
      result.outlier[i] = Mahalanobis(residuals[i], llt) > options.outlier_threshold;
    result.tags_to_markers = FromParameters(x);
    result.camera_to_tracker = FromParameters(y);
    result.refined = true;
  }

  double rotation_sum = 0, translation_sum = 0;
  int inliers = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Rigid3 left = poses[i].markers_to_tracker * result.tags_to_markers;
    const Rigid3 right = result.camera_to_tracker * poses[i].tags_to_camera;
    const double rotation_deg =
        DegreesFromRadians(RotationAngleBetween(left.linear(), right.linear()));
    const double translation_mm = (left.translation() - right.translation()).norm();
    result.rotation_residual_deg.push_back(rotation_deg);
    result.translation_residual_mm.push_back(translation_mm);
    if (result.outlier[i]) {
      ++result.outlier_count;
      continue;
    }
    rotation_sum += rotation_deg * rotation_deg;
    translation_sum += translation_mm * translation_mm;
    ++inliers;
  }
  if (inliers > 0) {
    result.rotation_rms_deg = std::sqrt(rotation_sum / inliers);
    result.translation_rms_mm = std::sqrt(translation_sum / inliers);
  }
  return result;
}

HandEyeMotionResult HandEyeFromMotions(const std::vector<HandEyePose>& poses,
                                       const HandEyeOptions& options) {
  HandEyeResult check;
  CheckMotion(poses, options, check);
  // OpenCV's names: bTg_i * gTc * cTt_i = bTt with b = Tracker, g = Markers, c = Tags,
  // t = Camera.
  std::vector<cv::Mat> r_gripper2base, t_gripper2base, r_target2cam, t_target2cam;
  for (const HandEyePose& pose : poses) {
    r_gripper2base.push_back(Rotation(pose.markers_to_tracker));
    t_gripper2base.push_back(Translation(pose.markers_to_tracker));
    const Rigid3 camera_to_tags = pose.tags_to_camera.inverse();
    r_target2cam.push_back(Rotation(camera_to_tags));
    t_target2cam.push_back(Translation(camera_to_tags));
  }
  cv::Mat r_cam2gripper, t_cam2gripper;
  cv::calibrateHandEye(r_gripper2base, t_gripper2base, r_target2cam, t_target2cam, r_cam2gripper,
                       t_cam2gripper, cv::CALIB_HAND_EYE_PARK);
  HandEyeMotionResult result;
  result.tags_to_markers = FromCv(r_cam2gripper, t_cam2gripper);
  std::vector<Rigid3> camera_to_tracker;
  for (const HandEyePose& pose : poses)
    camera_to_tracker.push_back(pose.markers_to_tracker * result.tags_to_markers *
                                pose.tags_to_camera.inverse());
  result.camera_to_tracker = AverageTransforms(camera_to_tracker);
  return result;
}

std::optional<Rigid3> InterpolateTimedPose(const std::vector<TimedPose>& samples, double time_s,
                                           double max_gap_s) {
  const auto after =
      std::lower_bound(samples.begin(), samples.end(), time_s,
                       [](const TimedPose& sample, double t) { return sample.timestamp_s < t; });
  if (after == samples.end()) return std::nullopt;
  if (after->timestamp_s == time_s) return after->transform;
  if (after == samples.begin()) return std::nullopt;
  const TimedPose& before = *(after - 1);
  const double span = after->timestamp_s - before.timestamp_s;
  if (span > max_gap_s) return std::nullopt;
  const double f = (time_s - before.timestamp_s) / span;
  const Eigen::Quaterniond q0(before.transform.linear()), q1(after->transform.linear());
  Rigid3 pose = Rigid3::Identity();
  pose.linear() = q0.slerp(f, q1).normalized().toRotationMatrix();
  pose.translation() =
      (1 - f) * before.transform.translation() + f * after->transform.translation();
  return pose;
}

double TrackerMaxGapS(std::span<const TimedPose> samples, const HandEyeTimeOffsetOptions& options) {
  if (samples.size() < 2) return options.min_gap_s;
  std::vector<double> intervals;
  intervals.reserve(samples.size() - 1);
  for (std::size_t i = 1; i < samples.size(); ++i)
    intervals.push_back(samples[i].timestamp_s - samples[i - 1].timestamp_s);
  const auto median = intervals.begin() + static_cast<std::ptrdiff_t>(intervals.size() / 2);
  std::nth_element(intervals.begin(), median, intervals.end());
  return std::max(options.min_gap_s, options.max_gap_periods * *median);
}

namespace {

// The RMS disagreement (rad) between the angles of the camera's relative rotations and the
// tracker's at the camera's times shifted by offset_s, over the samples usable at every offset.
// A disagreement is capped (at kCapRad) so a wrongly resolved tag flip does not rule.
struct AngleAgreement {
  const std::vector<TimedPose>& tracker;
  const std::vector<Eigen::Quaterniond>& camera;
  const std::vector<double>& camera_times;
  const HandEyeTimeOffsetOptions& options;
  double max_gap_s;
  static constexpr double kCapRad = 0.05;

  double Rms(double offset_s, int* comparisons) const {
    std::vector<Eigen::Quaterniond> tracker_at;
    for (double t : camera_times) {
      const std::optional<Rigid3> pose = InterpolateTimedPose(tracker, t + offset_s, max_gap_s);
      // The caller kept only times covered at every offset searched; never dereference an
      // empty one all the same (a gap shorter than the search range).
      tracker_at.emplace_back(pose ? Eigen::Quaterniond(pose->linear())
                                   : Eigen::Quaterniond(std::nan(""), 0, 0, 0));
    }
    double sum = 0;
    int n = 0;
    for (std::size_t i = 0; i < camera.size(); ++i)
      for (std::size_t j = i + 1;
           j < camera.size() && j <= i + static_cast<std::size_t>(options.max_partners); ++j) {
        const double camera_angle = camera[i].angularDistance(camera[j]);
        const double tracker_angle = tracker_at[i].angularDistance(tracker_at[j]);
        if (!std::isfinite(tracker_angle)) continue;  // no tracker pose there
        const double e = std::min(std::abs(camera_angle - tracker_angle), kCapRad);
        sum += e * e;
        ++n;
      }
    if (comparisons) *comparisons = n;
    // Nothing to compare is no agreement at all, never a perfect one.
    return n > 0 ? std::sqrt(sum / n) : std::numeric_limits<double>::infinity();
  }
};

}  // namespace

HandEyeTimeOffset EstimateHandEyeTimeOffset(const std::vector<TimedPose>& markers_to_tracker,
                                            const std::vector<TimedPose>& tags_to_camera,
                                            const HandEyeTimeOffsetOptions& options) {
  const double max_gap_s = TrackerMaxGapS(markers_to_tracker, options);
  // The camera samples with the tracker around them at both ends of the search.
  std::vector<Eigen::Quaterniond> camera;
  std::vector<double> camera_times;
  for (const TimedPose& sample : tags_to_camera) {
    const double t = sample.timestamp_s;
    if (InterpolateTimedPose(markers_to_tracker, t - options.max_offset_s, max_gap_s) &&
        InterpolateTimedPose(markers_to_tracker, t + options.max_offset_s, max_gap_s) &&
        InterpolateTimedPose(markers_to_tracker, t, max_gap_s)) {
      camera.emplace_back(sample.transform.linear());
      camera_times.push_back(t);
    }
  }
  constexpr std::size_t kMinSamples = 6;
  if (camera.size() < kMinSamples)
    throw RefusedInput("hand-eye: " + std::to_string(camera.size()) +
                       " camera samples have tracker samples around them, at least " +
                       std::to_string(kMinSamples) + " needed to align the two in time");
  const AngleAgreement agreement{markers_to_tracker, camera, camera_times, options, max_gap_s};

  // A coarse scan, then finer ones about the best.
  HandEyeTimeOffset result;
  result.max_gap_s = max_gap_s;
  double best_s = 0, best = agreement.Rms(0.0, &result.comparisons);
  result.rms_deg_at_zero = DegreesFromRadians(best);
  double from_s = -options.max_offset_s, to_s = options.max_offset_s, step_s = 0.005;
  for (int pass = 0; pass < 3; ++pass) {
    for (double d = from_s; d <= to_s + 1e-12; d += step_s) {
      const double rms = agreement.Rms(d, nullptr);
      if (rms < best) {
        best = rms;
        best_s = d;
      }
    }
    from_s = std::max(-options.max_offset_s, best_s - step_s);
    to_s = std::min(options.max_offset_s, best_s + step_s);
    step_s /= 5;
  }
  // At the edge of the search the true offset may lie beyond it: refuse rather than pair wrongly.
  if (std::abs(best_s) >= options.max_offset_s - 0.005) {
    throw RefusedInput("hand-eye: the time offset between the tracker and the camera came out at " +
                       FormatShortest(1000 * best_s) + " ms, the edge of the search (+-" +
                       FormatShortest(1000 * options.max_offset_s) +
                       " ms): the two clocks disagree by more, or the motion does not show it");
  }
  result.offset_s = best_s;
  result.rms_deg = DegreesFromRadians(agreement.Rms(best_s, &result.comparisons));
  return result;
}

}  // namespace ostnav::calibration
