#pragma once
// Shared by the camera pose and pixel-noise tests: the four-tag plate, its simulated body, corners
// with exact Gaussian noise, and the NEES of a pose estimate.

#include "core/pose_covariance.h"
#include "core/tag_layout.h"
#include "server/devices/camera/tag_detector.h"
#include "sim/camera/tag_renderer.h"

#include <Eigen/Cholesky>

#include <random>
#include <vector>

namespace ostnav::camera_test {

// A 120 mm plate with four 40 mm tags at (+-35, +-35) mm.
inline TagLayout PlateLayout() {
  TagLayout layout;
  layout.body = "Reference";
  int id = 10;
  for (double x : {-35.0, 35.0})
    for (double y : {-35.0, 35.0}) {
      TagPlacement tag;
      tag.id = id++;
      tag.size_mm = 40;
      tag.tag_to_body = Rigid3::Identity();
      tag.tag_to_body.translation() = Eigen::Vector3d(x, y, 0);
      layout.tags.push_back(tag);
    }
  return layout;
}

// The simulator's body of `layout` at `body_to_camera`, for rendering.
inline sim::SimTagBody SimBodyOf(const TagLayout& layout, const Rigid3& body_to_camera) {
  sim::SimTagBody body;
  body.name = layout.body;
  for (const auto& tag : layout.tags) body.tags.push_back({tag.id, tag.size_mm, tag.tag_to_body});
  body.body_to_camera = body_to_camera;
  return body;
}

// Detections of every corner of `layout` projected through `camera` (with its distortion) and
// displaced by N(0, sigma_px) per coordinate: the exact noise model.
inline std::vector<server::TagDetection> NoisyDetections(const sim::TagRenderer& camera,
                                                         const TagLayout& layout,
                                                         const Rigid3& body_to_camera,
                                                         double sigma_px, std::mt19937_64& rng) {
  std::normal_distribution<double> noise(0, sigma_px);
  std::vector<server::TagDetection> detections;
  for (const auto& tag : layout.tags) {
    server::TagDetection d;
    d.id = tag.id;
    const auto corners = layout.CornersInBody(tag);
    for (int k = 0; k < 4; ++k)
      d.corners_px[k] =
          camera.Project(body_to_camera * corners[k]) + Eigen::Vector2d(noise(rng), noise(rng));
    detections.push_back(d);
  }
  return detections;
}

// Normalised estimation error squared of an estimate against the truth (6 degrees of freedom).
inline double Nees(const Rigid3& truth, const Rigid3& estimate, const PoseCovariance& covariance) {
  const PoseTangent xi = Se3Log(truth * estimate.inverse());  // truth = Exp(xi) * estimate
  return xi.dot(covariance.ldlt().solve(xi));
}

}  // namespace ostnav::camera_test
