#include "sim/camera/plane_renderer.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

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

void CheckRenderOptions(const RenderOptions& options) {
  if (options.supersampling < 1 || options.supersampling > 16)
    throw std::invalid_argument("RenderOptions.supersampling must be 1..16");
  if (!(options.blur_sigma_px >= 0) || !(options.noise_sigma_grey >= 0) || !(options.exposure > 0))
    throw std::invalid_argument("RenderOptions: blur and noise must be >= 0, exposure > 0");
}

GrayImage Expose(const ReflectanceImage& light, const RenderOptions& options) {
  const int width = light.width;
  const int height = light.height;
  // cv::Mat over the values without copying them; the arithmetic below makes new images.
  const cv::Mat reflectance(height, width, CV_32F, const_cast<float*>(light.values.data()));
  cv::Mat grey = reflectance * (options.exposure * (options.white_grey - options.black_grey));
  grey += cv::Scalar(options.exposure * options.black_grey);
  if (options.blur_sigma_px > 0)
    cv::GaussianBlur(grey, grey, cv::Size(0, 0), options.blur_sigma_px);
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> noise(0.0, options.noise_sigma_grey);
  GrayImage image;
  image.width = width;
  image.height = height;
  image.pixels.resize(static_cast<std::size_t>(width) * height);
  for (int y = 0; y < height; ++y) {
    const float* row = grey.ptr<float>(y);
    for (int x = 0; x < width; ++x) {
      double value = row[x];
      if (options.noise_sigma_grey > 0) value += noise(rng);
      image.pixels[static_cast<std::size_t>(y) * width + x] =
          static_cast<std::uint8_t>(std::clamp(std::lround(value), 0L, 255L));
    }
  }
  return image;
}

PlaneRenderer::PlaneRenderer(SimCamera camera) : camera_(std::move(camera)) {
  if (camera_.width < 8 || camera_.height < 8 || !(camera_.fx > 0) || !(camera_.fy > 0))
    throw std::invalid_argument("SimCamera: image of at least 8x8 and positive fx, fy needed");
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

std::vector<Eigen::Vector2d> PlaneRenderer::Project(
    const std::vector<Eigen::Vector3d>& points_in_camera) const {
  if (points_in_camera.empty()) return {};
  std::vector<cv::Point3d> points;
  points.reserve(points_in_camera.size());
  for (const Eigen::Vector3d& p : points_in_camera) points.emplace_back(p.x(), p.y(), p.z());
  std::vector<cv::Point2d> pixels;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), CameraMatrix(camera_),
                    DistortionVector(camera_), pixels);
  std::vector<Eigen::Vector2d> result;
  result.reserve(pixels.size());
  for (const cv::Point2d& p : pixels) result.emplace_back(p.x, p.y);
  return result;
}

Eigen::Vector2d PlaneRenderer::Project(const Eigen::Vector3d& point_in_camera) const {
  return Project(std::vector<Eigen::Vector3d>{point_in_camera})[0];
}

std::optional<PixelBox> PlaneRenderer::OutlineBox(const Rigid3& plane_to_camera,
                                                  const PlaneRect& rect) const {
  constexpr int kEdgeSamples = 16;
  std::vector<Eigen::Vector3d> outline;
  outline.reserve(4 * kEdgeSamples);
  const double du = rect.u_max - rect.u_min;
  const double dv = rect.v_max - rect.v_min;
  for (int k = 0; k < kEdgeSamples; ++k) {
    const double a = static_cast<double>(k) / kEdgeSamples;
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(rect.u_min + a * du, rect.v_min, 0),
                                     Eigen::Vector3d(rect.u_max, rect.v_min + a * dv, 0),
                                     Eigen::Vector3d(rect.u_max - a * du, rect.v_max, 0),
                                     Eigen::Vector3d(rect.u_min, rect.v_max - a * dv, 0)}) {
      const Eigen::Vector3d c = plane_to_camera * p;
      if (c.z() <= 1e-3) return std::nullopt;
      outline.push_back(c);
    }
  }
  const int width = camera_.width;
  const int height = camera_.height;
  double min_x = width, min_y = height, max_x = -1, max_y = -1;
  for (const Eigen::Vector2d& p : Project(outline)) {
    min_x = std::min(min_x, p.x());
    min_y = std::min(min_y, p.y());
    max_x = std::max(max_x, p.x());
    max_y = std::max(max_y, p.y());
  }
  if (max_x < 0 || max_y < 0 || min_x > width - 1 || min_y > height - 1) return PixelBox{};
  // Clipped before the cast: a plane seen edge-on can project very far out.
  const auto clip = [](double value, int last) {
    return static_cast<int>(std::clamp(value, 0.0, static_cast<double>(last)));
  };
  PixelBox box;
  box.x0 = clip(std::floor(min_x) - 2, width - 1);
  box.y0 = clip(std::floor(min_y) - 2, height - 1);
  box.x1 = clip(std::ceil(max_x) + 2, width - 1);
  box.y1 = clip(std::ceil(max_y) + 2, height - 1);
  return box;
}

}  // namespace ostnav::sim
