#pragma once
// Renders what a camera sees of AprilTags placed on rigid bodies: each tag is a flat plate with
// the real tag bitmap (sim/camera/tag_bitmap.h) and a white margin, seen through the camera's
// pinhole model and lens distortion, anti-aliased by supersampling every pixel
// (sim/camera/plane_renderer.h), then occluded, blurred, exposed and made noisy as a real
// sensor would. The ground truth (each tag's pose and its four corners in pixels, exact to the
// supersampling) comes with every image.
//
//   TagRenderer renderer(camera);
//   const RenderedFrame frame = renderer.Render({body}, options);
//   frame.image (8-bit grey), frame.tags[i].corners_px, frame.tags[i].tag_to_camera
//
// Tag frame (the apriltag library's): origin at the tag centre, x to the right of the printed
// bitmap, y down it, z into the tag; units mm. Corner i of the library's order is, in the tag
// frame, (-s/2, +s/2), (+s/2, +s/2), (+s/2, -s/2), (-s/2, -s/2) for tag size s (the black
// square's edge): bottom-left, bottom-right, top-right, top-left of the printed bitmap.

#include "core/rigid_transform.h"
#include "sim/camera/plane_renderer.h"
#include "sim/camera/sim_camera.h"
#include "sim/camera/tag_bitmap.h"

#include <Eigen/Core>

#include <array>
#include <map>
#include <string>
#include <vector>

namespace ostnav::sim {

// One tag fixed on a body.
struct SimTag {
  int id = 0;
  double size_mm = 40;  // edge of the black border square
  Rigid3 tag_to_body = Rigid3::Identity();
};

// A rigid body carrying tags, where it is relative to the camera.
struct SimTagBody {
  std::string name;  // "Reference", "Stylus"
  std::vector<SimTag> tags;
  Rigid3 body_to_camera = Rigid3::Identity();
};

// Ground truth of one rendered tag.
struct TagTruth {
  std::string body;
  int id = 0;
  double size_mm = 0;
  Rigid3 tag_to_camera = Rigid3::Identity();
  // The four corners in the library's order, in pixels (OpenCV convention), with distortion.
  std::array<Eigen::Vector2d, 4> corners_px;
  bool in_view = false;          // the whole plate is in front of the camera and inside the image
  double occluded_fraction = 0;  // of the black square's pixels under an occluder
};

struct RenderedFrame {
  GrayImage image;
  std::vector<TagTruth> tags;  // every tag of every body, in the order given
};

class TagRenderer {
 public:
  explicit TagRenderer(SimCamera camera, std::string family = "tag36h11");

  const SimCamera& camera() const { return plane_.camera(); }

  // Throws std::invalid_argument for a tag id outside the family or bad options.
  RenderedFrame Render(const std::vector<SimTagBody>& bodies, const RenderOptions& options);

  // The pixel (OpenCV convention, distorted) where the camera sees point_in_camera (mm, z > 0).
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_camera) const;

 private:
  const TagBitmap& Bitmap(int id);

  PlaneRenderer plane_;  // the camera's rays; paints each tag's plate
  std::string family_;
  std::map<int, TagBitmap> bitmaps_;
};

}  // namespace ostnav::sim
