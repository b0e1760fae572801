#pragma once
// What one stereo frame shows: the objects placed in the HMD frame and the text on top. The scene
// (hmd_client/scene_frame.h) builds it from the live transforms; the renderer only draws it, so
// everything that decides what is shown, hidden or flagged is testable without OpenGL.

#include "core/rigid_transform.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace ostnav::hmd {

enum class DrawStyle {
  kShaded,   // lit by a headlight: anatomy, instruments
  kUnlit,    // flat colour: markers, lines, halos, test points
  kWarning,  // hatched in the warning colour: placed by a pose that is not trustworthy
};

struct DrawItem {
  int mesh = -1;  // index into the renderer's meshes (StereoRenderer::AddMesh)
  Rigid3 object_to_hmd = Rigid3::Identity();
  double scale = 1.0;  // uniform scale of the mesh before placing it (unit spheres as halos)
  Eigen::Vector4f colour{1, 1, 1, 1};  // RGBA, alpha < 1 is drawn blended after the opaque ones
  DrawStyle style = DrawStyle::kShaded;
};

// An uncertainty halo (hmd_client/uncertainty_halo.h): drawn per eye as the circle that holds the
// true point's projection with 95 % probability, its radius from J C J^T through that eye's own
// projection, with `label` (the 3-D bound in mm) beside it.
struct HaloMark {
  Eigen::Vector3d centre_in_hmd = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_in_hmd = Eigen::Matrix3d::Zero();  // mm^2
  std::string label;
  Eigen::Vector4f colour{0.55f, 0.55f, 1.0f, 1.0f};
};

struct DrawList {
  // Opaque items are drawn first; translucent ones (alpha < 1) after them, back to front for
  // each eye.
  std::vector<DrawItem> items;
  std::vector<HaloMark> halos;  // on top of the items, under the text
  // Red banner across the top of each eye when not empty: what is lost and why, one line each.
  std::vector<std::string> banner;
  // Lines of numbers under the banner (tip-to-target distance, angle, uncertainty).
  std::vector<std::string> numbers;
  // One line at the bottom of each eye: pose age at display, frame rate.
  std::string hud;
};

}  // namespace ostnav::hmd
