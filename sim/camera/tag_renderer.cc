#include "sim/camera/tag_renderer.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>

namespace ostnav::sim {
namespace {

cv::Mat CameraMatrix(const SimCamera& camera) {
  return (cv::Mat_<double>(3, 3) << camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
}

cv::Mat DistortionVector(const SimCamera& camera) {
  if (camera.distortion.empty()) return cv::Mat();
  return cv::Mat(camera.distortion, true).reshape(1, 1);
}

void CheckOptions(const RenderOptions& options) {
  if (options.supersampling < 1 || options.supersampling > 16)
    throw std::invalid_argument("RenderOptions.supersampling must be 1..16");
  if (!(options.blur_sigma_px >= 0) || !(options.noise_sigma_grey >= 0) || !(options.exposure > 0))
    throw std::invalid_argument("RenderOptions: blur and noise must be >= 0, exposure > 0");
  if (options.white_margin_cells < 0)
    throw std::invalid_argument("RenderOptions.white_margin_cells must be >= 0");
}

// Fraction of the pixel square centred on (x, y) that the rectangle covers.
double PixelCoverage(int x, int y, const Occluder& o) {
  const double w = std::max(0.0, std::min(x + 0.5, o.x1) - std::max(x - 0.5, o.x0));
  const double h = std::max(0.0, std::min(y + 0.5, o.y1) - std::max(y - 0.5, o.y0));
  return w * h;
}

bool Inside(const Eigen::Vector2d& p, const Occluder& o) {
  return p.x() >= o.x0 && p.x() <= o.x1 && p.y() >= o.y0 && p.y() <= o.y1;
}

}  // namespace

TagRenderer::TagRenderer(SimCamera camera, std::string family)
    : camera_(std::move(camera)), family_(std::move(family)) {
  if (camera_.width < 8 || camera_.height < 8 || !(camera_.fx > 0) || !(camera_.fy > 0))
    throw std::invalid_argument("SimCamera: image of at least 8x8 and positive fx, fy needed");
  MakeTagBitmap(family_, 0);  // checks the family name
  // Undistort every pixel centre once, iterating to 1e-12 so the rendered geometry is exact.
  std::vector<cv::Point2d> centres;
  centres.reserve(static_cast<std::size_t>(camera_.width) * camera_.height);
  for (int y = 0; y < camera_.height; ++y)
    for (int x = 0; x < camera_.width; ++x) centres.emplace_back(x, y);
  std::vector<cv::Point2d> rays;
  if (camera_.distortion.empty()) {
    for (const cv::Point2d& c : centres)
      rays.emplace_back((c.x - camera_.cx) / camera_.fx, (c.y - camera_.cy) / camera_.fy);
  } else {
    cv::undistortPoints(
        centres, rays, CameraMatrix(camera_), DistortionVector(camera_), cv::noArray(),
        cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 40, 1e-13));
  }
  normalised_rays_.resize(rays.size() * 2);
  for (std::size_t i = 0; i < rays.size(); ++i) {
    normalised_rays_[2 * i] = rays[i].x;
    normalised_rays_[2 * i + 1] = rays[i].y;
  }
}

const TagBitmap& TagRenderer::Bitmap(int id) {
  auto it = bitmaps_.find(id);
  if (it == bitmaps_.end()) it = bitmaps_.emplace(id, MakeTagBitmap(family_, id)).first;
  return it->second;
}

Eigen::Vector2d TagRenderer::Project(const Eigen::Vector3d& point_in_camera) const {
  const std::vector<cv::Point3d> points = {
      {point_in_camera.x(), point_in_camera.y(), point_in_camera.z()}};
  std::vector<cv::Point2d> pixels;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), CameraMatrix(camera_),
                    DistortionVector(camera_), pixels);
  return {pixels[0].x, pixels[0].y};
}

RenderedFrame TagRenderer::Render(const std::vector<SimTagBody>& bodies,
                                  const RenderOptions& options) {
  CheckOptions(options);
  const int width = camera_.width;
  const int height = camera_.height;
  cv::Mat reflectance(height, width, CV_32F, cv::Scalar(options.background_reflectance));

  RenderedFrame frame;
  for (const SimTagBody& body : bodies) {
    for (const SimTag& tag : body.tags) {
      if (!(tag.size_mm > 0)) throw std::invalid_argument("SimTag.size_mm must be positive");
      Bitmap(tag.id);  // checks the id
      TagTruth truth;
      truth.body = body.name;
      truth.id = tag.id;
      truth.size_mm = tag.size_mm;
      truth.tag_to_camera = body.body_to_camera * tag.tag_to_body;
      const double h = tag.size_mm / 2;
      const std::array<Eigen::Vector3d, 4> corners_in_tag = {
          Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0), Eigen::Vector3d(h, -h, 0),
          Eigen::Vector3d(-h, -h, 0)};
      bool corners_visible = true;
      for (int i = 0; i < 4; ++i) {
        const Eigen::Vector3d c = truth.tag_to_camera * corners_in_tag[i];
        if (c.z() <= 1e-6) {
          corners_visible = false;
          truth.corners_px[i] = Eigen::Vector2d::Constant(std::nan(""));
          continue;
        }
        truth.corners_px[i] = Project(c);
        if (truth.corners_px[i].x() < 0 || truth.corners_px[i].y() < 0 ||
            truth.corners_px[i].x() > width - 1 || truth.corners_px[i].y() > height - 1)
          corners_visible = false;
      }
      truth.in_view = corners_visible;
      frame.tags.push_back(truth);
    }
  }

  // Paint the plates far to near, so nearer plates cover farther ones.
  std::vector<std::size_t> order(frame.tags.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return frame.tags[a].tag_to_camera.translation().z() >
           frame.tags[b].tag_to_camera.translation().z();
  });
  const int s = options.supersampling;
  const double inv_samples = 1.0 / (s * s);
  for (std::size_t index : order) {
    TagTruth& truth = frame.tags[index];
    const TagBitmap& bitmap = Bitmap(truth.id);
    const Rigid3& tag_to_camera = truth.tag_to_camera;
    const double cell_mm = truth.size_mm / bitmap.width_at_border;
    const double plate_half_mm =
        cell_mm * std::max(bitmap.total_width / 2.0,
                           bitmap.width_at_border / 2.0 + options.white_margin_cells);
    const double bitmap_origin_mm = -cell_mm * bitmap.total_width / 2.0;
    // The printed side faces the camera when the tag's z axis (into the tag) points away from it.
    if (tag_to_camera.linear().col(2).dot(tag_to_camera.translation()) <= 0) {
      truth.in_view = false;
      continue;
    }
    // Bounding box of the plate's outline in the image (edges sampled: distortion bends them).
    double min_x = width, min_y = height, max_x = -1, max_y = -1;
    bool in_front = true;
    constexpr int kEdgeSamples = 8;
    for (int edge = 0; edge < 4 && in_front; ++edge) {
      for (int k = 0; k < kEdgeSamples; ++k) {
        const double a = -plate_half_mm + 2 * plate_half_mm * k / kEdgeSamples;
        const double b = (edge < 2) ? -plate_half_mm : plate_half_mm;
        const Eigen::Vector3d p_tag =
            (edge % 2 == 0) ? Eigen::Vector3d(a, b, 0) : Eigen::Vector3d(b, -a, 0);
        const Eigen::Vector3d p = tag_to_camera * p_tag;
        if (p.z() <= 1e-3) {
          in_front = false;
          break;
        }
        const Eigen::Vector2d px = Project(p);
        min_x = std::min(min_x, px.x());
        min_y = std::min(min_y, px.y());
        max_x = std::max(max_x, px.x());
        max_y = std::max(max_y, px.y());
      }
    }
    if (!in_front) {
      truth.in_view = false;
      continue;
    }
    const int x0 = std::max(0, static_cast<int>(std::floor(min_x)) - 2);
    const int y0 = std::max(0, static_cast<int>(std::floor(min_y)) - 2);
    const int x1 = std::min(width - 1, static_cast<int>(std::ceil(max_x)) + 2);
    const int y1 = std::min(height - 1, static_cast<int>(std::ceil(max_y)) + 2);

    // A ray (x, y, 1) meets the tag plane at tag point (u, v) with (u, v, 1) ~ H^-1 (x, y, 1),
    // H = [r1 r2 t]; the third component is 1/depth, positive in front of the camera.
    Eigen::Matrix3d plane_to_ray;
    plane_to_ray.col(0) = tag_to_camera.linear().col(0);
    plane_to_ray.col(1) = tag_to_camera.linear().col(1);
    plane_to_ray.col(2) = tag_to_camera.translation();
    const Eigen::Matrix3d ray_to_plane = plane_to_ray.inverse();
    for (int y = y0; y <= y1; ++y) {
      float* row = reflectance.ptr<float>(y);
      for (int x = x0; x <= x1; ++x) {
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
            const double rx = (1 - fy) * ((1 - fx) * r00[0] + fx * r00[2]) +
                              fy * ((1 - fx) * r10[0] + fx * r10[2]);
            const double ry = (1 - fy) * ((1 - fx) * r00[1] + fx * r00[3]) +
                              fy * ((1 - fx) * r10[1] + fx * r10[3]);
            const Eigen::Vector3d q = ray_to_plane * Eigen::Vector3d(rx, ry, 1);
            if (q.z() <= 0) continue;
            const double u = q.x() / q.z();
            const double v = q.y() / q.z();
            if (std::abs(u) > plate_half_mm || std::abs(v) > plate_half_mm) continue;
            ++hits;
            const int column = static_cast<int>(std::floor((u - bitmap_origin_mm) / cell_mm));
            const int cell_row = static_cast<int>(std::floor((v - bitmap_origin_mm) / cell_mm));
            const bool on_bitmap = column >= 0 && column < bitmap.total_width && cell_row >= 0 &&
                                   cell_row < bitmap.total_width;
            sum += on_bitmap ? bitmap.at(column, cell_row) / 255.0 : 1.0;  // margin is white
          }
        }
        if (hits == 0) continue;
        row[x] = static_cast<float>(row[x] * (1.0 - hits * inv_samples) + sum * inv_samples);
      }
    }
  }

  // Occluders are nearer than every tag.
  for (const Occluder& occluder : options.occluders) {
    const int ox0 = std::max(0, static_cast<int>(std::floor(occluder.x0)));
    const int oy0 = std::max(0, static_cast<int>(std::floor(occluder.y0)));
    const int ox1 = std::min(width - 1, static_cast<int>(std::ceil(occluder.x1)));
    const int oy1 = std::min(height - 1, static_cast<int>(std::ceil(occluder.y1)));
    for (int y = oy0; y <= oy1; ++y) {
      float* row = reflectance.ptr<float>(y);
      for (int x = ox0; x <= ox1; ++x) {
        const double c = PixelCoverage(x, y, occluder);
        row[x] = static_cast<float>(row[x] * (1 - c) + occluder.reflectance * c);
      }
    }
  }
  for (TagTruth& truth : frame.tags) {
    if (options.occluders.empty()) break;
    // Sample the black square on a 20x20 grid and count the samples under an occluder.
    constexpr int kGrid = 20;
    int covered = 0, seen = 0;
    for (int i = 0; i < kGrid; ++i) {
      for (int j = 0; j < kGrid; ++j) {
        const Eigen::Vector3d p_tag(truth.size_mm * ((i + 0.5) / kGrid - 0.5),
                                    truth.size_mm * ((j + 0.5) / kGrid - 0.5), 0);
        const Eigen::Vector3d p = truth.tag_to_camera * p_tag;
        if (p.z() <= 1e-3) continue;
        ++seen;
        const Eigen::Vector2d px = Project(p);
        for (const Occluder& occluder : options.occluders) {
          if (Inside(px, occluder)) {
            ++covered;
            break;
          }
        }
      }
    }
    truth.occluded_fraction = seen > 0 ? static_cast<double>(covered) / seen : 0;
  }

  // Light to grey levels, optics, sensor noise, 8 bits.
  cv::Mat grey = reflectance * (options.exposure * (options.white_grey - options.black_grey));
  grey += cv::Scalar(options.exposure * options.black_grey);
  if (options.blur_sigma_px > 0)
    cv::GaussianBlur(grey, grey, cv::Size(0, 0), options.blur_sigma_px);
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> noise(0.0, options.noise_sigma_grey);
  frame.image.width = width;
  frame.image.height = height;
  frame.image.pixels.resize(static_cast<std::size_t>(width) * height);
  for (int y = 0; y < height; ++y) {
    const float* row = grey.ptr<float>(y);
    for (int x = 0; x < width; ++x) {
      double value = row[x];
      if (options.noise_sigma_grey > 0) value += noise(rng);
      frame.image.pixels[static_cast<std::size_t>(y) * width + x] =
          static_cast<std::uint8_t>(std::clamp(std::lround(value), 0L, 255L));
    }
  }
  return frame;
}

}  // namespace ostnav::sim
