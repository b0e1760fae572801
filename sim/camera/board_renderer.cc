#include "sim/camera/board_renderer.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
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

}  // namespace

BoardRenderer::BoardRenderer(SimCamera camera, calibration::BoardSpec board)
    : camera_(std::move(camera)), board_(std::move(board)) {
  if (camera_.width < 8 || camera_.height < 8 || !(camera_.fx > 0) || !(camera_.fy > 0))
    throw std::invalid_argument("SimCamera: image of at least 8x8 and positive fx, fy needed");
  if (board_.columns < 2 || board_.rows < 2)
    throw std::invalid_argument("BoardRenderer: a board of at least 2x2 needed");
  points_ = calibration::BoardPoints(board_);
  switch (board_.kind) {
    case calibration::BoardKind::kChessboard: {
      const double s = board_.square_mm;  // squares from -s to COLS * s, then a square of margin
      x_min_ = -2 * s;
      y_min_ = -2 * s;
      x_max_ = (board_.columns + 1) * s;
      y_max_ = (board_.rows + 1) * s;
      break;
    }
    case calibration::BoardKind::kCharuco: {
      const double s = board_.square_mm;
      x_min_ = -s;
      y_min_ = -s;
      x_max_ = (board_.columns + 1) * s;
      y_max_ = (board_.rows + 1) * s;
      markers_ = calibration::CharucoMarkers(board_);
      for (std::size_t m = 0; m < markers_.size(); ++m) {
        const Eigen::Vector3d centre = (markers_[m].corners[0] + markers_[m].corners[2]) / 2;
        marker_in_square_[{static_cast<int>(std::floor(centre.x() / s)),
                           static_cast<int>(std::floor(centre.y() / s))}] = m;
      }
      break;
    }
    case calibration::BoardKind::kAprilGrid: {
      const double reach = board_.tag_mm / 2 + board_.spacing_mm;
      const Eigen::Vector3d last =
          calibration::AprilGridTagCentre(board_, board_.columns * board_.rows - 1);
      x_min_ = -reach;
      y_min_ = -reach;
      x_max_ = last.x() + reach;
      y_max_ = last.y() + reach;
      for (int k = 0; k < board_.columns * board_.rows; ++k)
        tags_.push_back(MakeTagBitmap(board_.family, k));
      break;
    }
  }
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

double BoardRenderer::Reflectance(double x, double y) const {
  if (x < x_min_ || x > x_max_ || y < y_min_ || y > y_max_) return -1;
  switch (board_.kind) {
    case calibration::BoardKind::kChessboard: {
      const double s = board_.square_mm;
      const int i = static_cast<int>(std::floor(x / s)) + 1;  // squares 0 .. COLS across
      const int j = static_cast<int>(std::floor(y / s)) + 1;
      if (i < 0 || i > board_.columns || j < 0 || j > board_.rows) return 1;  // margin
      return (i + j) % 2 == 0 ? 0 : 1;
    }
    case calibration::BoardKind::kCharuco: {
      const double s = board_.square_mm;
      const int i = static_cast<int>(std::floor(x / s));
      const int j = static_cast<int>(std::floor(y / s));
      if (i < 0 || i >= board_.columns || j < 0 || j >= board_.rows) return 1;  // margin
      const auto it = marker_in_square_.find({i, j});
      if (it == marker_in_square_.end()) return 0;  // a black square
      const calibration::PrintedMarker& marker = markers_[it->second];
      const Eigen::Vector3d p(x, y, 0);
      const Eigen::Vector3d across = marker.corners[1] - marker.corners[0];
      const Eigen::Vector3d down = marker.corners[3] - marker.corners[0];
      const double a = (p - marker.corners[0]).dot(across) / across.squaredNorm();
      const double b = (p - marker.corners[0]).dot(down) / down.squaredNorm();
      if (a < 0 || a >= 1 || b < 0 || b >= 1) return 1;  // the white square around the marker
      const int n = marker.cells_per_side;
      return marker.cells[static_cast<int>(b * n) * n + static_cast<int>(a * n)] / 255.0;
    }
    case calibration::BoardKind::kAprilGrid: {
      const double pitch = board_.tag_mm + board_.spacing_mm;
      const int column =
          std::clamp(static_cast<int>(std::lround(x / pitch)), 0, board_.columns - 1);
      const int row = std::clamp(static_cast<int>(std::lround(y / pitch)), 0, board_.rows - 1);
      const TagBitmap& tag = tags_[row * board_.columns + column];
      const double cell = board_.tag_mm / tag.width_at_border;
      const double origin = -cell * tag.total_width / 2;
      const int c = static_cast<int>(std::floor((x - column * pitch - origin) / cell));
      const int r = static_cast<int>(std::floor((y - row * pitch - origin) / cell));
      if (c < 0 || c >= tag.total_width || r < 0 || r >= tag.total_width) return 1;
      return tag.at(c, r) / 255.0;
    }
  }
  return -1;
}

RenderedBoard BoardRenderer::Render(const Rigid3& board_to_camera,
                                    const RenderOptions& options) const {
  if (options.supersampling < 1 || options.supersampling > 16)
    throw std::invalid_argument("RenderOptions.supersampling must be 1..16");
  if (!(options.blur_sigma_px >= 0) || !(options.noise_sigma_grey >= 0) || !(options.exposure > 0))
    throw std::invalid_argument("RenderOptions: blur and noise must be >= 0, exposure > 0");
  const int width = camera_.width;
  const int height = camera_.height;
  cv::Mat reflectance(height, width, CV_32F, cv::Scalar(options.background_reflectance));

  RenderedBoard result;
  const bool facing = board_to_camera.linear().col(2).dot(board_to_camera.translation()) > 0;
  if (facing) {
    // A ray (x, y, 1) meets the board plane at board point (u, v) with (u, v, 1) ~ H^-1 (x, y, 1),
    // H = [r1 r2 t]; the third component is 1/depth, positive in front of the camera.
    Eigen::Matrix3d plane_to_ray;
    plane_to_ray.col(0) = board_to_camera.linear().col(0);
    plane_to_ray.col(1) = board_to_camera.linear().col(1);
    plane_to_ray.col(2) = board_to_camera.translation();
    const Eigen::Matrix3d ray_to_plane = plane_to_ray.inverse();
    // Only the pixels inside the board's outline (its edges sampled: distortion bends them), or
    // every pixel when part of the board is behind the camera.
    int x0 = 0, y0 = 0, x1 = width - 1, y1 = height - 1;
    std::vector<cv::Point3d> outline;
    bool in_front = true;
    constexpr int kEdgeSamples = 16;
    for (int k = 0; k < kEdgeSamples; ++k) {
      const double a = static_cast<double>(k) / kEdgeSamples;
      for (const Eigen::Vector3d& p :
           {Eigen::Vector3d(x_min_ + a * (x_max_ - x_min_), y_min_, 0),
            Eigen::Vector3d(x_max_, y_min_ + a * (y_max_ - y_min_), 0),
            Eigen::Vector3d(x_max_ - a * (x_max_ - x_min_), y_max_, 0),
            Eigen::Vector3d(x_min_, y_max_ - a * (y_max_ - y_min_), 0)}) {
        const Eigen::Vector3d c = board_to_camera * p;
        in_front = in_front && c.z() > 1e-3;
        outline.emplace_back(c.x(), c.y(), c.z());
      }
    }
    if (in_front) {
      std::vector<cv::Point2d> pixels;
      cv::projectPoints(outline, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), CameraMatrix(camera_),
                        DistortionVector(camera_), pixels);
      double min_x = width, min_y = height, max_x = -1, max_y = -1;
      for (const cv::Point2d& p : pixels) {
        min_x = std::min(min_x, p.x);
        min_y = std::min(min_y, p.y);
        max_x = std::max(max_x, p.x);
        max_y = std::max(max_y, p.y);
      }
      x0 = std::clamp(static_cast<int>(std::floor(min_x)) - 2, 0, width - 1);
      y0 = std::clamp(static_cast<int>(std::floor(min_y)) - 2, 0, height - 1);
      x1 = std::clamp(static_cast<int>(std::ceil(max_x)) + 2, 0, width - 1);
      y1 = std::clamp(static_cast<int>(std::ceil(max_y)) + 2, 0, height - 1);
      if (max_x < 0 || max_y < 0 || min_x > width - 1 || min_y > height - 1) x1 = x0 - 1;  // none
    }
    const int s = options.supersampling;
    const double inv_samples = 1.0 / (s * s);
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
            const double value = Reflectance(q.x() / q.z(), q.y() / q.z());
            if (value < 0) continue;
            ++hits;
            sum += value;
          }
        }
        if (hits == 0) continue;
        row[x] = static_cast<float>(row[x] * (1.0 - hits * inv_samples) + sum * inv_samples);
      }
    }
    // Ground truth: the points in front of the camera whose pixel is inside the image.
    std::vector<cv::Point3d> in_camera;
    std::vector<int> ids;
    for (std::size_t i = 0; i < points_.size(); ++i) {
      const Eigen::Vector3d p = board_to_camera * points_[i];
      if (p.z() <= 1e-3) continue;
      in_camera.emplace_back(p.x(), p.y(), p.z());
      ids.push_back(static_cast<int>(i));
    }
    if (!in_camera.empty()) {
      std::vector<cv::Point2d> pixels;
      cv::projectPoints(in_camera, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), CameraMatrix(camera_),
                        DistortionVector(camera_), pixels);
      for (std::size_t i = 0; i < pixels.size(); ++i) {
        if (pixels[i].x < 0 || pixels[i].y < 0 || pixels[i].x > width - 1 ||
            pixels[i].y > height - 1)
          continue;
        result.point_ids.push_back(ids[i]);
        result.pixels.emplace_back(pixels[i].x, pixels[i].y);
      }
    }
  }

  // Light to grey levels, optics, sensor noise, 8 bits.
  cv::Mat grey = reflectance * (options.exposure * (options.white_grey - options.black_grey));
  grey += cv::Scalar(options.exposure * options.black_grey);
  if (options.blur_sigma_px > 0)
    cv::GaussianBlur(grey, grey, cv::Size(0, 0), options.blur_sigma_px);
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> noise(0.0, options.noise_sigma_grey);
  result.image.width = width;
  result.image.height = height;
  result.image.pixels.resize(static_cast<std::size_t>(width) * height);
  for (int y = 0; y < height; ++y) {
    const float* row = grey.ptr<float>(y);
    for (int x = 0; x < width; ++x) {
      double value = row[x];
      if (options.noise_sigma_grey > 0) value += noise(rng);
      result.image.pixels[static_cast<std::size_t>(y) * width + x] =
          static_cast<std::uint8_t>(std::clamp(std::lround(value), 0L, 255L));
    }
  }
  return result;
}

}  // namespace ostnav::sim
