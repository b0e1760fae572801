#pragma once
// Renders what a camera sees of AprilTags placed on rigid bodies: each tag is a flat plate with
// the real tag bitmap (sim/camera/tag_bitmap.h) and a white margin, seen through the camera's
// pinhole model and lens distortion, anti-aliased by supersampling every pixel, then blurred,
// exposed, occluded and made noisy as a real sensor would. The ground truth (each tag's pose and
// its four corners in pixels, exact to the supersampling) comes with every image.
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
#include "sim/camera/sim_camera.h"
#include "sim/camera/tag_bitmap.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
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

// Something in front of the tags (a hand, an instrument), as a rectangle in pixels.
struct Occluder {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // pixel rectangle [x0, x1] x [y0, y1]
  double reflectance = 0.35;              // 0 black .. 1 white
};

struct RenderOptions {
  int supersampling = 4;        // samples per pixel per axis (4: 16 samples)
  double blur_sigma_px = 0.8;   // Gaussian optical blur; 0 for none
  double noise_sigma_grey = 2;  // Gaussian sensor noise in grey levels (of 255); 0 for none
  double exposure = 1.0;        // multiplies the light; above 1 saturates whites
  double black_grey = 25;       // grey level of the printed black at exposure 1
  double white_grey = 225;      // grey level of the printed white at exposure 1
  double background_reflectance = 0.5;
  int white_margin_cells = 1;  // white plate around the black border, in tag cells
  std::vector<Occluder> occluders;
  unsigned seed = 1;  // for the noise
};

struct GrayImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  // row-major, stride = width

  std::uint8_t at(int x, int y) const { return pixels[static_cast<std::size_t>(y) * width + x]; }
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

  const SimCamera& camera() const { return camera_; }

  // Throws std::invalid_argument for a tag id outside the family or bad options.
  RenderedFrame Render(const std::vector<SimTagBody>& bodies, const RenderOptions& options);

  // The pixel (OpenCV convention, distorted) where the camera sees point_in_camera (mm, z > 0).
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_camera) const;

 private:
  const TagBitmap& Bitmap(int id);

  SimCamera camera_;
  std::string family_;
  std::map<int, TagBitmap> bitmaps_;
  // For every pixel centre, the undistorted normalised image coordinates (x/z, y/z) of its ray,
  // interleaved x, y; interpolated bilinearly for the sub-pixel samples.
  std::vector<double> normalised_rays_;
};

}  // namespace ostnav::sim
