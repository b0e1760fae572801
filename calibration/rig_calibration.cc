#include "calibration/rig_calibration.h"

#include "core/refused_input.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <opencv2/calib3d.hpp>

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

namespace ostnav::calibration {
namespace {

// The points of the body one camera saw in one frame: body frame (mm) and ideal pixels.
struct BodyView {
  std::vector<Eigen::Vector3d> body_points;
  std::vector<Eigen::Vector2d> ideal_pixels;
  Rigid3 body_to_camera = Rigid3::Identity();  // by PnP
};

// A pose as 6 numbers for Ceres: angle-axis rotation, then translation.
std::array<double, 6> ToParameters(const Rigid3& t) {
  const Eigen::AngleAxisd aa(t.linear());
  const Eigen::Vector3d r = aa.axis() * aa.angle();
  return {r.x(), r.y(), r.z(), t.translation().x(), t.translation().y(), t.translation().z()};
}
Rigid3 FromParameters(const std::array<double, 6>& p) {
  return FromRotationVector(Eigen::Vector3d(p[0], p[1], p[2]), Eigen::Vector3d(p[3], p[4], p[5]));
}

bool Coplanar(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) scatter += (p - mean) * (p - mean).transpose();
  const Eigen::Vector3d s = Eigen::JacobiSVD<Eigen::Matrix3d>(scatter).singularValues();
  return s(2) <= 1e-9 * s(0);
}

// BodyToCamera by PnP on ideal pixels of a camera with the given focal lengths and centre.
Rigid3 SolvePnp(const PinholeCamera& camera, const BodyView& view) {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (std::size_t i = 0; i < view.body_points.size(); ++i) {
    object.emplace_back(view.body_points[i].x(), view.body_points[i].y(), view.body_points[i].z());
    image.emplace_back(view.ideal_pixels[i].x(), view.ideal_pixels[i].y());
  }
  const cv::Matx33d k(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  cv::Mat rvec, tvec;
  cv::solvePnP(object, image, k, cv::noArray(), rvec, tvec, false,
               Coplanar(view.body_points) ? cv::SOLVEPNP_IPPE : cv::SOLVEPNP_SQPNP);
  cv::solvePnPRefineLM(object, image, k, cv::noArray(), rvec, tvec);
  return FromRotationVector(
      Eigen::Vector3d(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2)),
      Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
}

// The ideal pixel of body point X seen by a camera at RigToCamera in frame BodyToRig.
struct CornerReprojection {
  CornerReprojection(const Eigen::Vector3d& point, const Eigen::Vector2d& pixel, double fx,
                     double fy, double cx, double cy)
      : point_(point), pixel_(pixel), fx_(fx), fy_(fy), cx_(cx), cy_(cy) {}

  template <typename T>
  bool operator()(const T* rig_to_camera, const T* body_to_rig, T* residual) const {
    const T x[3] = {T(point_.x()), T(point_.y()), T(point_.z())};
    T in_rig[3], in_camera[3];
    ceres::AngleAxisRotatePoint(body_to_rig, x, in_rig);
    for (int i = 0; i < 3; ++i) in_rig[i] += body_to_rig[3 + i];
    ceres::AngleAxisRotatePoint(rig_to_camera, in_rig, in_camera);
    for (int i = 0; i < 3; ++i) in_camera[i] += rig_to_camera[3 + i];
    residual[0] = T(fx_) * in_camera[0] / in_camera[2] + T(cx_) - T(pixel_.x());
    residual[1] = T(fy_) * in_camera[1] / in_camera[2] + T(cy_) - T(pixel_.y());
    return true;
  }

  Eigen::Vector3d point_;
  Eigen::Vector2d pixel_;
  double fx_, fy_, cx_, cy_;
};

}  // namespace

Rigid3 AverageTransforms(const std::vector<Rigid3>& transforms) {
  if (transforms.empty()) throw std::invalid_argument("AverageTransforms: no transforms");
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  for (const Rigid3& t : transforms) {
    sum += t.linear();
    translation += t.translation();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  Rigid3 mean = Rigid3::Identity();
  mean.linear() = svd.matrixU() * d * svd.matrixV().transpose();
  mean.translation() = translation / static_cast<double>(transforms.size());
  return mean;
}

RigCalibrationResult CalibrateRig(const std::vector<PinholeCamera>& cameras,
                                  const TagLayout& layout,
                                  const std::vector<RigTagObservation>& observations,
                                  const RigCalibrationOptions& options) {
  const int camera_count = static_cast<int>(cameras.size());
  if (camera_count < 2) throw RefusedInput("rig calibration: at least two cameras needed");

  // 1. Group the corners by camera and frame, undistorted, and solve each group's PnP.
  std::vector<std::map<int, BodyView>> views(camera_count);
  for (const RigTagObservation& o : observations) {
    if (o.camera < 0 || o.camera >= camera_count)
      throw std::invalid_argument("rig calibration: an observation names camera " +
                                  std::to_string(o.camera) + " of " + std::to_string(camera_count));
    const TagPlacement* tag = layout.Find(o.tag_id);
    if (tag == nullptr) continue;  // not on this body
    BodyView& view = views[o.camera][o.frame];
    const std::vector<Eigen::Vector3d> corners = layout.CornersInBody(*tag);
    const std::vector<Eigen::Vector2d> ideal = cameras[o.camera].Undistort(
        std::vector<Eigen::Vector2d>(o.corners_px.begin(), o.corners_px.end()));
    view.body_points.insert(view.body_points.end(), corners.begin(), corners.end());
    view.ideal_pixels.insert(view.ideal_pixels.end(), ideal.begin(), ideal.end());
  }
  RigCalibrationResult result;
  result.cameras.resize(camera_count);
  for (int c = 0; c < camera_count; ++c) {
    if (views[c].empty())
      throw RefusedInput("rig calibration: camera " + std::to_string(c) + " never sees a tag of " +
                         layout.body);
    for (auto& [frame, view] : views[c]) view.body_to_camera = SolvePnp(cameras[c], view);
    result.cameras[c].frames = static_cast<int>(views[c].size());
  }

  // 2. Pairwise PnP averaging, linking cameras outward from camera 0.
  std::vector<bool> linked(camera_count, false);
  linked[0] = true;
  for (bool progress = true; progress;) {
    progress = false;
    for (int c = 1; c < camera_count; ++c) {
      if (linked[c]) continue;
      for (int k = 0; k < camera_count && !linked[c]; ++k) {
        if (!linked[k]) continue;
        std::vector<Rigid3> c_to_k;
        for (const auto& [frame, view] : views[c]) {
          const auto other = views[k].find(frame);
          if (other == views[k].end()) continue;
          c_to_k.push_back(other->second.body_to_camera * view.body_to_camera.inverse());
        }
        if (static_cast<int>(c_to_k.size()) < options.min_shared_frames) continue;
        result.cameras[c].initial_camera_to_rig =
            result.cameras[k].initial_camera_to_rig * AverageTransforms(c_to_k);
        linked[c] = true;
        progress = true;
      }
    }
  }
  for (int c = 1; c < camera_count; ++c)
    if (!linked[c])
      throw RefusedInput("rig calibration: camera " + std::to_string(c) + " shares fewer than " +
                         std::to_string(options.min_shared_frames) +
                         " frames with the other cameras (show the body to it and another "
                         "camera at once)");

  // Each frame's initial BodyToRig from the camera that saw most of the body.
  std::map<int, std::array<double, 6>> body_parameters;
  std::map<int, std::size_t> best_count;
  for (int c = 0; c < camera_count; ++c)
    for (const auto& [frame, view] : views[c])
      if (view.body_points.size() > best_count[frame]) {
        best_count[frame] = view.body_points.size();
        body_parameters[frame] =
            ToParameters(result.cameras[c].initial_camera_to_rig * view.body_to_camera);
      }

  // 3. Bundle adjustment.
  std::vector<std::array<double, 6>> camera_parameters(camera_count);
  for (int c = 0; c < camera_count; ++c)
    camera_parameters[c] = ToParameters(result.cameras[c].initial_camera_to_rig.inverse());
  ceres::Problem problem;
  for (int c = 0; c < camera_count; ++c)
    for (const auto& [frame, view] : views[c])
      for (std::size_t i = 0; i < view.body_points.size(); ++i)
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<CornerReprojection, 2, 6, 6>(
                new CornerReprojection(view.body_points[i], view.ideal_pixels[i], cameras[c].fx,
                                       cameras[c].fy, cameras[c].cx, cameras[c].cy)),
            new ceres::HuberLoss(options.huber_px), camera_parameters[c].data(),
            body_parameters[frame].data());
  problem.SetParameterBlockConstant(camera_parameters[0].data());
  ceres::Solver::Options solver;
  // The reduced system is over the cameras only (6 numbers each): small and dense.
  solver.linear_solver_type = ceres::DENSE_SCHUR;
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = 1e-12;
  solver.parameter_tolerance = 1e-12;
  solver.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  result.converged = summary.termination_type == ceres::CONVERGENCE;
  result.solver_report = summary.BriefReport();

  // Residuals per camera.
  double total_sum = 0;
  int total_inliers = 0;
  for (int c = 0; c < camera_count; ++c) {
    RigCameraResult& camera = result.cameras[c];
    camera.camera_to_rig = FromParameters(camera_parameters[c]).inverse();
    double sum = 0;
    int inliers = 0;
    for (const auto& [frame, view] : views[c]) {
      const Rigid3 body_to_camera =
          camera.camera_to_rig.inverse() * FromParameters(body_parameters[frame]);
      for (std::size_t i = 0; i < view.body_points.size(); ++i) {
        const Eigen::Vector3d p = body_to_camera * view.body_points[i];
        const Eigen::Vector2d pixel(cameras[c].fx * p.x() / p.z() + cameras[c].cx,
                                    cameras[c].fy * p.y() / p.z() + cameras[c].cy);
        const double error = (pixel - view.ideal_pixels[i]).norm();
        ++camera.corners;
        if (error > options.outlier_px) {
          ++camera.outliers;
          continue;
        }
        sum += error * error;
        ++inliers;
      }
    }
    camera.rms_px = inliers > 0 ? std::sqrt(sum / inliers) : 0;
    total_sum += sum;
    total_inliers += inliers;
  }
  result.rms_px = total_inliers > 0 ? std::sqrt(total_sum / total_inliers) : 0;
  for (const auto& [frame, parameters] : body_parameters)
    result.body_to_rig[frame] = FromParameters(parameters);
  return result;
}

}  // namespace ostnav::calibration
