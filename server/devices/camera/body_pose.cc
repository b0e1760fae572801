#include "server/devices/camera/body_pose.h"

#include "server/devices/camera/reprojection_covariance.h"

#include <map>

namespace ostnav::server {

std::optional<BodyPose> EstimateBodyPose(const TagLayout& layout,
                                         const std::vector<TagDetection>& detections,
                                         const CameraIntrinsics& intrinsics,
                                         const BodyPoseOptions& options,
                                         const std::optional<Rigid3>& previous_body_to_camera) {
  // The body's detections, an id seen twice dropped (ids are unique in a scene).
  std::map<int, int> count;
  for (const TagDetection& d : detections) ++count[d.id];
  std::vector<const TagDetection*> seen;
  for (const TagDetection& d : detections)
    if (count[d.id] == 1 && layout.Find(d.id)) seen.push_back(&d);
  if (seen.empty()) return std::nullopt;

  std::vector<Eigen::Vector3d> object;
  std::vector<Eigen::Vector2d> distorted;
  for (const TagDetection* d : seen) {
    const std::vector<Eigen::Vector3d> corners = layout.CornersInBody(*layout.Find(d->id));
    object.insert(object.end(), corners.begin(), corners.end());
    distorted.insert(distorted.end(), d->corners_px.begin(), d->corners_px.end());
  }
  const std::vector<Eigen::Vector2d> ideal = UndistortPixels(intrinsics, distorted);

  BodyPose result;
  for (const TagDetection* d : seen) result.tag_ids.push_back(d->id);

  // Candidates: both IPPE solutions of every tag, carried to the body frame.
  Rigid3 start = Rigid3::Identity();
  double start_error = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < seen.size(); ++k) {
    const TagPlacement& placement = *layout.Find(seen[k]->id);
    std::array<Eigen::Vector2d, 4> tag_ideal;
    for (int i = 0; i < 4; ++i) tag_ideal[i] = ideal[4 * k + i];
    std::optional<Rigid3> previous_tag_to_camera;
    if (previous_body_to_camera)
      previous_tag_to_camera = *previous_body_to_camera * placement.tag_to_body;
    const TagPose tag = EstimateTagPose(tag_ideal, placement.size_mm, intrinsics, options.tag,
                                        previous_tag_to_camera);
    if (seen.size() == 1) {
      // One tag: its own resolution is all there is.
      result.body_to_camera = tag.best.tag_to_camera * placement.tag_to_body.inverse();
      result.ambiguous = tag.choice == TagPoseChoice::kAmbiguous;
      start_error = 0;
      break;
    }
    for (const TagPoseSolution* solution : {&tag.best, tag.second ? &*tag.second : nullptr}) {
      if (!solution) continue;
      const Rigid3 candidate = solution->tag_to_camera * placement.tag_to_body.inverse();
      const double error = ReprojectionRms(object, ideal, intrinsics, candidate);
      if (error < start_error) {
        start_error = error;
        start = candidate;
      }
    }
  }
  if (seen.size() > 1) {
    const TagPoseSolution refined = RefinePose(object, ideal, intrinsics, start);
    result.body_to_camera = refined.tag_to_camera;
  }
  result.reprojection_px = ReprojectionRms(object, ideal, intrinsics, result.body_to_camera);
  if (!(result.reprojection_px <= options.max_reprojection_px)) return std::nullopt;
  result.covariance = ReprojectionCovariance(
      object, result.body_to_camera, intrinsics.fx, intrinsics.fy, options.tag.sigma_px,
      SharedOffsetCovariance(intrinsics, options.tag.shared_offset_px));
  return result;
}

}  // namespace ostnav::server
