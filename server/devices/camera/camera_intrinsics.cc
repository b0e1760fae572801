#include "server/devices/camera/camera_intrinsics.h"

#include "core/config_reader.h"

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>

namespace ostnav::server {

Eigen::Matrix3d CameraIntrinsics::CameraMatrix() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

namespace {

CameraIntrinsics FromNode(const ConfigNode& root) {
  CameraIntrinsics intrinsics;
  intrinsics.fx = root.Required<double>("fx", Positive());
  intrinsics.fy = root.Required<double>("fy", Positive());
  intrinsics.cx = root.Required<double>("cx");
  intrinsics.cy = root.Required<double>("cy");
  intrinsics.distortion = root.Optional<std::vector<double>>("distortion", {});
  const std::size_t n = intrinsics.distortion.size();
  if (n != 0 && n != 4 && n != 5 && n != 8 && n != 12 && n != 14)
    root.FailAt(
        "distortion",
        "expected 0, 4, 5, 8, 12 or 14 coefficients (OpenCV's order), found " + std::to_string(n));
  for (double value : intrinsics.distortion)
    if (!std::isfinite(value)) root.FailAt("distortion", "coefficients must be finite");
  intrinsics.rms_px = root.Optional<double>("rms_px", 0.0, InRange(0.0, 1e6));
  intrinsics.per_image_px = root.Optional<std::vector<double>>("per_image_px", {});
  intrinsics.width = root.Optional<int>("width", 0, AtLeast(0));
  intrinsics.height = root.Optional<int>("height", 0, AtLeast(0));
  const std::vector<double> principal_point_sd =
      root.Optional<std::vector<double>>("principal_point_sd_px", {});
  if (!principal_point_sd.empty()) {
    if (principal_point_sd.size() != 2) {
      std::string reason = "expected 2 numbers (cx, cy), found ";
      reason += std::to_string(principal_point_sd.size());
      root.FailAt("principal_point_sd_px", reason);
    }
    for (double value : principal_point_sd)
      if (!std::isfinite(value) || value < 0)
        root.FailAt("principal_point_sd_px", "standard errors must be finite and >= 0");
    intrinsics.cx_sd_px = principal_point_sd[0];
    intrinsics.cy_sd_px = principal_point_sd[1];
  }
  root.RejectUnknownKeys();
  return intrinsics;
}

}  // namespace

CameraIntrinsics LoadCameraIntrinsics(const std::filesystem::path& file) {
  return FromNode(LoadConfigFile(file));
}

CameraIntrinsics ParseCameraIntrinsics(const std::string& text, const std::filesystem::path& file) {
  return FromNode(ParseConfigText(text, file));
}

std::string FormatCameraIntrinsics(const CameraIntrinsics& intrinsics) {
  nlohmann::ordered_json json;
  json["fx"] = intrinsics.fx;
  json["fy"] = intrinsics.fy;
  json["cx"] = intrinsics.cx;
  json["cy"] = intrinsics.cy;
  json["distortion"] = intrinsics.distortion;
  json["rms_px"] = intrinsics.rms_px;
  json["per_image_px"] = intrinsics.per_image_px;
  if (intrinsics.width > 0) json["width"] = intrinsics.width;
  if (intrinsics.height > 0) json["height"] = intrinsics.height;
  if (intrinsics.cx_sd_px > 0 || intrinsics.cy_sd_px > 0)
    json["principal_point_sd_px"] = {intrinsics.cx_sd_px, intrinsics.cy_sd_px};
  return json.dump(2) + "\n";
}

std::vector<Eigen::Vector2d> UndistortPixels(const CameraIntrinsics& intrinsics,
                                             const std::vector<Eigen::Vector2d>& pixels) {
  if (pixels.empty()) return {};
  if (intrinsics.distortion.empty()) return pixels;
  std::vector<cv::Point2d> in, out;
  in.reserve(pixels.size());
  for (const Eigen::Vector2d& p : pixels) in.emplace_back(p.x(), p.y());
  const cv::Matx33d k(intrinsics.fx, 0, intrinsics.cx, 0, intrinsics.fy, intrinsics.cy, 0, 0, 1);
  cv::undistortPoints(in, out, k, intrinsics.distortion, cv::noArray(), k,
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-10));
  std::vector<Eigen::Vector2d> result;
  result.reserve(out.size());
  for (const cv::Point2d& p : out) result.emplace_back(p.x, p.y);
  return result;
}

}  // namespace ostnav::server
