#include "calibration/hand_eye.h"

#include "calibration/rig_calibration.h"
#include "core/refused_input.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <opencv2/calib3d.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>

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

// The discrepancy between A_i X and Y B_i, whitened by the two sides' noise: rotation (3), then
// translation in the camera's axes (3).
struct HandEyeResidual {
  HandEyeResidual(const HandEyePose& pose, const HandEyeOptions& options) {
    const Eigen::Quaterniond qa(pose.markers_to_tracker.linear());
    const Eigen::Quaterniond qb(pose.tags_to_camera.linear());
    qa_ = {qa.w(), qa.x(), qa.y(), qa.z()};
    qb_ = {qb.w(), qb.x(), qb.y(), qb.z()};
    ra_ = pose.markers_to_tracker.linear();
    ta_ = pose.markers_to_tracker.translation();
    tb_ = pose.tags_to_camera.translation();
    const auto rss = [](double a, double b) { return std::sqrt(a * a + b * b); };
    rotation_sigma_rad_ = RadiansFromDegrees(
        rss(options.tracker_rotation_sigma_deg, options.camera_rotation_sigma_deg));
    lateral_sigma_mm_ = rss(options.tracker_translation_sigma_mm, options.camera_lateral_sigma_mm);
    depth_sigma_mm_ = rss(options.tracker_translation_sigma_mm, options.camera_depth_sigma_mm);
  }

  // x: TagsToMarkers, y: CameraToTracker (angle-axis, translation).
  template <typename T>
  bool operator()(const T* x, const T* y, T* residual) const {
    T qx[4], qy[4], qa[4], qb[4], ql[4], qr[4], qr_conj[4], qe[4];
    ceres::AngleAxisToQuaternion(x, qx);
    ceres::AngleAxisToQuaternion(y, qy);
    for (int i = 0; i < 4; ++i) {
      qa[i] = T(qa_[i]);
      qb[i] = T(qb_[i]);
    }
    ceres::QuaternionProduct(qa, qx, ql);  // A X
    ceres::QuaternionProduct(qy, qb, qr);  // Y B
    qr_conj[0] = qr[0];
    for (int i = 1; i < 4; ++i) qr_conj[i] = -qr[i];
    ceres::QuaternionProduct(qr_conj, ql, qe);
    T angle_axis[3];
    ceres::QuaternionToAngleAxis(qe, angle_axis);
    for (int i = 0; i < 3; ++i) residual[i] = angle_axis[i] / T(rotation_sigma_rad_);

    // Translations of A X and Y B in the tracker frame.
    T t_left[3], t_right[3], tb[3] = {T(tb_.x()), T(tb_.y()), T(tb_.z())};
    for (int i = 0; i < 3; ++i)
      t_left[i] = T(ra_(i, 0)) * x[3] + T(ra_(i, 1)) * x[4] + T(ra_(i, 2)) * x[5] + T(ta_(i));
    ceres::AngleAxisRotatePoint(y, tb, t_right);
    T difference[3], in_camera[3], y_inverse[3] = {-y[0], -y[1], -y[2]};
    for (int i = 0; i < 3; ++i) difference[i] = t_left[i] - (t_right[i] + y[3 + i]);
    ceres::AngleAxisRotatePoint(y_inverse, difference, in_camera);
    residual[3] = in_camera[0] / T(lateral_sigma_mm_);
    residual[4] = in_camera[1] / T(lateral_sigma_mm_);
    residual[5] = in_camera[2] / T(depth_sigma_mm_);
    return true;
  }

  std::array<double, 4> qa_, qb_;
  Eigen::Matrix3d ra_;
  Eigen::Vector3d ta_, tb_;
  double rotation_sigma_rad_ = 0, lateral_sigma_mm_ = 0, depth_sigma_mm_ = 0;
};

double WhitenedNorm(const HandEyePose& pose, const HandEyeOptions& options,
                    const std::array<double, 6>& x, const std::array<double, 6>& y) {
  const HandEyeResidual residual(pose, options);
  double r[6];
  residual(x.data(), y.data(), r);
  double sum = 0;
  for (double v : r) sum += v * v;
  return std::sqrt(sum);
}

void Refine(const std::vector<HandEyePose>& poses, const std::vector<bool>& use,
            const HandEyeOptions& options, bool robust, std::array<double, 6>& x,
            std::array<double, 6>& y) {
  ceres::Problem problem;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (!use[i]) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<HandEyeResidual, 6, 6, 6>(
                                 new HandEyeResidual(poses[i], options)),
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
    std::array<double, 6> x = ToParameters(result.tags_to_markers);
    std::array<double, 6> y = ToParameters(result.camera_to_tracker);
    std::vector<bool> use(poses.size(), true);
    Refine(poses, use, options, /*robust=*/true, x, y);
    int inliers = 0;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      use[i] = WhitenedNorm(poses[i], options, x, y) <= options.outlier_threshold;
      inliers += use[i] ? 1 : 0;
    }
    // Least squares over the inliers, for the efficiency the robust loss gives up.
    if (inliers >= options.min_poses) Refine(poses, use, options, /*robust=*/false, x, y);
    for (std::size_t i = 0; i < poses.size(); ++i)
      result.outlier[i] = WhitenedNorm(poses[i], options, x, y) > options.outlier_threshold;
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

}  // namespace ostnav::calibration
