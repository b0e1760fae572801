#pragma once
// What the tag and board renderers (sim/camera/tag_renderer.h, board_renderer.h) share: a
// camera's pixel rays, painting a flat printed plane into an image of reflectances, and turning
// that light into an 8-bit sensor image.
//
// A plane is painted by following each sub-pixel sample's ray (undistorted once per pixel
// centre, interpolated bilinearly between them) to the plane through the plane's homography:
// a ray (x, y, 1) meets the plane at plane point (u, v) with (u, v, 1) ~ H^-1 (x, y, 1),
// H = [r1 r2 t]. Every pixel is supersampled s x s; the samples that hit the plane replace
// their share of what was painted before, so planes painted far to near cover each other.
//
//   PlaneRenderer plane(camera);
//   ReflectanceImage light(camera.width, camera.height, options.background_reflectance);
//   if (PlaneRenderer::FacesCamera(plate_to_camera))
//     if (const auto box = plane.OutlineBox(plate_to_camera, {-h, h, -h, h}))
//       plane.Paint(plate_to_camera, *box, options.supersampling,
//                   [&](double u, double v) { return PrintedAt(u, v); }, light);
//   const GrayImage image = Expose(light, options);
//
// Plane frame: points (u, v, 0) in mm; its z axis points into the printed side's back, so the
// print faces the camera when z points away from it. Pixels: OpenCV's convention.

#include "core/rigid_transform.h"
#include "sim/camera/sim_camera.h"

#include <Eigen/Core>
#include <Eigen/LU>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace ostnav::sim {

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
  int white_margin_cells = 1;       // tags: white plate around the black border, in tag cells
  std::vector<Occluder> occluders;  // tags only
  unsigned seed = 1;                // for the noise
};

// Throws std::invalid_argument for a supersampling outside 1..16, a negative blur or noise, or
// an exposure that is not positive.
void CheckRenderOptions(const RenderOptions& options);

struct GrayImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  // row-major, stride = width

  std::uint8_t at(int x, int y) const { return pixels[static_cast<std::size_t>(y) * width + x]; }
};

// The light reaching each pixel before the sensor: reflectance 0 (black) .. 1 (white).
struct ReflectanceImage {
  ReflectanceImage(int width, int height, double background)
      : width(width),
        height(height),
        values(static_cast<std::size_t>(width) * height, static_cast<float>(background)) {}

  float* row(int y) { return values.data() + static_cast<std::size_t>(y) * width; }

  int width;
  int height;
  std::vector<float> values;  // row-major, stride = width
};

// Light to grey levels (exposure, black and white levels), optical blur, seeded sensor noise,
// rounded and clamped to 8 bits.
GrayImage Expose(const ReflectanceImage& light, const RenderOptions& options);

// A rectangle of a plane, in the plane's (u, v) mm.
struct PlaneRect {
  double u_min = 0, u_max = 0, v_min = 0, v_max = 0;
};

// An inclusive box of pixels [x0, x1] x [y0, y1]; empty when x1 < x0 or y1 < y0.
struct PixelBox {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
};

class PlaneRenderer {
 public:
  // Undistorts every pixel centre once (to 1e-13, so the rendered geometry is exact). Throws
  // std::invalid_argument for an image under 8x8 or focal lengths that are not positive.
  explicit PlaneRenderer(SimCamera camera);

  const SimCamera& camera() const { return camera_; }

  // The pixel (OpenCV convention, distorted) where the camera sees point_in_camera (mm, z > 0).
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_camera) const;
  std::vector<Eigen::Vector2d> Project(const std::vector<Eigen::Vector3d>& points_in_camera) const;

  // True when the plane's printed side faces the camera (its z axis points away from it).
  static bool FacesCamera(const Rigid3& plane_to_camera) {
    return plane_to_camera.linear().col(2).dot(plane_to_camera.translation()) > 0;
  }

  // The pixels the rectangle may cover: the box of its outline (each edge sampled, since
  // distortion bends it) grown by 2 pixels and clipped to the image (empty when it is all
  // outside). nullopt when part of the outline is at or behind the camera.
  std::optional<PixelBox> OutlineBox(const Rigid3& plane_to_camera, const PlaneRect& rect) const;

  // The whole image.
  PixelBox Everything() const { return {0, 0, camera_.width - 1, camera_.height - 1}; }

  // Paints the plane into the pixels of box with s x s samples per pixel. reflectance_at(u, v)
  // gives the print's reflectance at plane point (u, v) mm, or a negative value off the plane
  // (that sample keeps what was there).
  template <typename ReflectanceAt>
  void Paint(const Rigid3& plane_to_camera, const PixelBox& box, int supersampling,
             const ReflectanceAt& reflectance_at, ReflectanceImage& light) const;

 private:
  SimCamera camera_;
  // For every pixel centre, the undistorted normalised image coordinates (x/z, y/z) of its ray,
  // interleaved x, y; interpolated bilinearly for the sub-pixel samples.
  std::vector<double> normalised_rays_;
};

template <typename ReflectanceAt>
void PlaneRenderer::Paint(const Rigid3& plane_to_camera, const PixelBox& box, int supersampling,
                          const ReflectanceAt& reflectance_at, ReflectanceImage& light) const {
  const int width = camera_.width;
  const int height = camera_.height;
  Eigen::Matrix3d plane_to_ray;  // H = [r1 r2 t]; H^-1's third component is 1/depth
  plane_to_ray.col(0) = plane_to_camera.linear().col(0);
  plane_to_ray.col(1) = plane_to_camera.linear().col(1);
  plane_to_ray.col(2) = plane_to_camera.translation();
  const Eigen::Matrix3d ray_to_plane = plane_to_ray.inverse();
  const int s = supersampling;
  const double inv_samples = 1.0 / (s * s);
  for (int y = box.y0; y <= box.y1; ++y) {
    float* row = light.row(y);
    for (int x = box.x0; x <= box.x1; ++x) {
      double sum = 0;
      int hits = 0;
      for (int sy = 0; sy < s; ++sy) {
        const double py = std::clamp(y + (sy + 0.5) / s - 0.5, 0.0, height - 1.0);
        const int iy = std::min(static_cast<int>(py), height - 2);
        const double fy = py - iy;
        for (int sx = 0; sx < s; ++sx) {
          const double px = std::clamp(x + (sx + 0.5) / s - 0.5, 0.0, width - 1.0);
          const int ix = std::min(static_cast<int>(px), width - 2);
          const double fx = px - ix;
          const double* r00 = &normalised_rays_[2 * (static_cast<std::size_t>(iy) * width + ix)];
          const double* r10 = r00 + 2 * width;
          const double rx =
              (1 - fy) * ((1 - fx) * r00[0] + fx * r00[2]) + fy * ((1 - fx) * r10[0] + fx * r10[2]);
          const double ry =
              (1 - fy) * ((1 - fx) * r00[1] + fx * r00[3]) + fy * ((1 - fx) * r10[1] + fx * r10[3]);
          const Eigen::Vector3d q = ray_to_plane * Eigen::Vector3d(rx, ry, 1);
          if (q.z() <= 0) continue;  // the plane is behind the camera along this ray
          const double value = reflectance_at(q.x() / q.z(), q.y() / q.z());
          if (value < 0) continue;
          ++hits;
          sum += value;
        }
      }
      if (hits == 0) continue;
      row[x] = static_cast<float>(row[x] * (1.0 - hits * inv_samples) + sum * inv_samples);
    }
  }
}

}  // namespace ostnav::sim
