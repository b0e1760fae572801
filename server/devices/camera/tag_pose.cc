#include "server/devices/camera/tag_pose.h"

#include "server/devices/camera/reprojection_covariance.h"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ostnav::server {
namespace {

// Two refined solutions closer than this in rotation (0.1 degree) are one.
constexpr double kSameSolutionRad = 0.1 * 3.14159265358979323846 / 180.0;

cv::Matx33d CvCameraMatrix(const CameraIntrinsics& intrinsics) {
  return {intrinsics.fx, 0, intrinsics.cx, 0, intrinsics.fy, intrinsics.cy, 0, 0, 1};
}

Rigid3 FromRvecTvec(const cv::Vec3d& rvec, const cv::Vec3d& tvec) {
  return FromRotationVector(Eigen::Vector3d(rvec[0], rvec[1], rvec[2]),
                            Eigen::Vector3d(tvec[0], tvec[1], tvec[2]));
}

void ToRvecTvec(const Rigid3& pose, cv::Vec3d& rvec, cv::Vec3d& tvec) {
  const Eigen::Vector3d r = ToRotationVector(pose.linear());
  rvec = cv::Vec3d(r.x(), r.y(), r.z());
  tvec = cv::Vec3d(pose.translation().x(), pose.translation().y(), pose.translation().z());
}

std::vector<cv::Point3d> CvPoints(const std::vector<Eigen::Vector3d>& points) {
  std::vector<cv::Point3d> out;
  out.reserve(points.size());
  for (const auto& p : points) out.emplace_back(p.x(), p.y(), p.z());
  return out;
}

std::vector<cv::Point2d> CvPixels(const std::vector<Eigen::Vector2d>& pixels) {
  std::vector<cv::Point2d> out;
  out.reserve(pixels.size());
  for (const auto& p : pixels) out.emplace_back(p.x(), p.y());
  return out;
}

}  // namespace

double ReprojectionRms(const std::vector<Eigen::Vector3d>& object_points,
                       const std::vector<Eigen::Vector2d>& ideal_pixels,
                       const CameraIntrinsics& intrinsics, const Rigid3& object_to_camera) {
  double sum = 0;
  for (std::size_t i = 0; i < object_points.size(); ++i) {
    const Eigen::Vector3d p = object_to_camera * object_points[i];
    if (p.z() <= 0) return std::numeric_limits<double>::infinity();
    const Eigen::Vector2d pixel(intrinsics.fx * p.x() / p.z() + intrinsics.cx,
                                intrinsics.fy * p.y() / p.z() + intrinsics.cy);
    sum += (pixel - ideal_pixels[i]).squaredNorm();
  }
  return std::sqrt(sum / std::max<std::size_t>(1, object_points.size()));
}

TagPoseSolution RefinePose(const std::vector<Eigen::Vector3d>& object_points,
                           const std::vector<Eigen::Vector2d>& ideal_pixels,
                           const CameraIntrinsics& intrinsics, const Rigid3& object_to_camera) {
  cv::Vec3d rvec, tvec;
  ToRvecTvec(object_to_camera, rvec, tvec);
  cv::solvePnPRefineLM(
      CvPoints(object_points), CvPixels(ideal_pixels), CvCameraMatrix(intrinsics), cv::noArray(),
      rvec, tvec, cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 1e-12));
  TagPoseSolution solution;
  solution.tag_to_camera = FromRvecTvec(rvec, tvec);
  solution.reprojection_px =
      ReprojectionRms(object_points, ideal_pixels, intrinsics, solution.tag_to_camera);
  // LM can only improve on a good start; keep the start if it did not.
  const double start = ReprojectionRms(object_points, ideal_pixels, intrinsics, object_to_camera);
  if (!(solution.reprojection_px <= start)) return {object_to_camera, start};
  return solution;
}

TagPose EstimateTagPose(const std::array<Eigen::Vector2d, 4>& ideal_corners_px, double tag_size_mm,
                        const CameraIntrinsics& intrinsics, const TagPoseOptions& options,
                        const std::optional<Rigid3>& previous_tag_to_camera) {
  if (!(tag_size_mm > 0)) throw std::invalid_argument("tag pose: tag size must be positive");
  for (const auto& c : ideal_corners_px)
    if (!c.allFinite()) throw std::invalid_argument("tag pose: corners must be finite");
  const std::array<Eigen::Vector3d, 4> corners = TagCornersInTag(tag_size_mm);
  const std::vector<Eigen::Vector3d> object(corners.begin(), corners.end());
  const std::vector<Eigen::Vector2d> pixels(ideal_corners_px.begin(), ideal_corners_px.end());

  std::vector<cv::Mat> rvecs, tvecs;
  cv::solvePnPGeneric(CvPoints(object), CvPixels(pixels), CvCameraMatrix(intrinsics), cv::noArray(),
                      rvecs, tvecs, false, cv::SOLVEPNP_IPPE_SQUARE);
  std::vector<TagPoseSolution> solutions;
  for (std::size_t k = 0; k < rvecs.size(); ++k) {
    const Rigid3 start = FromRvecTvec(cv::Vec3d(rvecs[k]), cv::Vec3d(tvecs[k]));
    if (start.translation().z() <= 0) continue;
    solutions.push_back(RefinePose(object, pixels, intrinsics, start));
  }
  if (solutions.empty()) throw std::invalid_argument("tag pose: IPPE found no pose in front");
  std::sort(solutions.begin(), solutions.end(),
            [](const auto& a, const auto& b) { return a.reprojection_px < b.reprojection_px; });

  // Refinement can bring both starts to the same minimum: then there is no second pose.
  if (solutions.size() > 1 &&
      RotationAngleBetween(solutions[0].tag_to_camera.linear(),
                           solutions[1].tag_to_camera.linear()) < kSameSolutionRad)
    solutions.resize(1);

  TagPose pose;
  pose.best = solutions[0];
  if (solutions.size() > 1) {
    pose.second = solutions[1];
    pose.error_ratio = solutions[1].reprojection_px / std::max(solutions[0].reprojection_px, 1e-9);
  } else {
    pose.error_ratio = std::numeric_limits<double>::infinity();
  }

  pose.choice = TagPoseChoice::kAmbiguous;
  if (!pose.second) pose.choice = TagPoseChoice::kByErrorRatio;  // only one pose: no flip
  if (previous_tag_to_camera && pose.second) {
    const double to_best =
        RotationAngleBetween(previous_tag_to_camera->linear(), pose.best.tag_to_camera.linear());
    const double to_second =
        RotationAngleBetween(previous_tag_to_camera->linear(), pose.second->tag_to_camera.linear());
    if (to_second * options.previous_pose_margin < to_best) {
      std::swap(pose.best, *pose.second);
      pose.choice = TagPoseChoice::kByPreviousPose;
    } else if (to_best * options.previous_pose_margin < to_second) {
      pose.choice = TagPoseChoice::kByPreviousPose;
    }
  }
  if (pose.choice == TagPoseChoice::kAmbiguous && pose.error_ratio > options.min_error_ratio)
    pose.choice = TagPoseChoice::kByErrorRatio;

  pose.covariance = ReprojectionCovariance(
      object, pose.best.tag_to_camera, intrinsics.fx, intrinsics.fy, options.sigma_px,
      SharedOffsetCovariance(intrinsics, options.shared_offset_px));
  return pose;
}

}  // namespace ostnav::server
