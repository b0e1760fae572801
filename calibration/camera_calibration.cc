#include "calibration/camera_calibration.h"

#include "core/atomic_file.h"
#include "core/config_reader.h"
#include "core/refused_input.h"

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ostnav::calibration {
namespace {

// Fewer points than this cannot give a view's six pose numbers and still constrain the camera.
constexpr std::size_t kMinPointsPerView = 6;

cv::Matx33d CameraMatrix(const PinholeCamera& camera) {
  return {camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1};
}

std::string Degrees(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f", value);
  return text;
}

}  // namespace

Eigen::Vector2d PinholeCamera::Project(const Eigen::Vector3d& point_in_camera) const {
  const std::vector<cv::Point3d> points = {
      {point_in_camera.x(), point_in_camera.y(), point_in_camera.z()}};
  std::vector<cv::Point2d> pixels;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), CameraMatrix(*this), distortion,
                    pixels);
  return {pixels[0].x, pixels[0].y};
}

std::vector<Eigen::Vector2d> PinholeCamera::Undistort(
    const std::vector<Eigen::Vector2d>& pixels) const {
  if (pixels.empty() || distortion.empty()) return pixels;
  std::vector<cv::Point2d> in, out;
  for (const Eigen::Vector2d& p : pixels) in.emplace_back(p.x(), p.y());
  const cv::Matx33d k = CameraMatrix(*this);
  cv::undistortPoints(in, out, k, distortion, cv::noArray(), k,
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-10));
  std::vector<Eigen::Vector2d> result;
  for (const cv::Point2d& p : out) result.emplace_back(p.x, p.y);
  return result;
}

CameraCalibrationResult CalibrateCamera(const std::vector<CameraCalibrationView>& views, int width,
                                        int height, const CameraCalibrationOptions& options) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("camera calibration: no image size");
  if (static_cast<int>(views.size()) < options.min_views)
    throw RefusedInput("camera calibration: " + std::to_string(views.size()) +
                       " views with the board found, at least " +
                       std::to_string(options.min_views) +
                       " needed (tilt the board in different directions, fill the image)");
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  for (const CameraCalibrationView& view : views) {
    if (view.board_points.size() != view.pixels.size())
      throw std::invalid_argument("camera calibration: " + view.name +
                                  ": points and pixels differ in number");
    if (view.board_points.size() < kMinPointsPerView)
      throw RefusedInput("camera calibration: " + view.name + ": only " +
                         std::to_string(view.board_points.size()) + " board points, at least " +
                         std::to_string(kMinPointsPerView) + " needed");
    std::vector<cv::Point3f> object;
    std::vector<cv::Point2f> image;
    for (std::size_t i = 0; i < view.pixels.size(); ++i) {
      object.emplace_back(view.board_points[i].x(), view.board_points[i].y(),
                          view.board_points[i].z());
      image.emplace_back(view.pixels[i].x(), view.pixels[i].y());
    }
    object_points.push_back(std::move(object));
    image_points.push_back(std::move(image));
  }

  cv::Mat camera_matrix, distortion, intrinsics_sd, extrinsics_sd, per_view_errors;
  std::vector<cv::Mat> rvecs, tvecs;
  int flags = 0;
  if (options.fix_k3) flags |= cv::CALIB_FIX_K3;
  const double rms = cv::calibrateCamera(
      object_points, image_points, cv::Size(width, height), camera_matrix, distortion, rvecs, tvecs,
      intrinsics_sd, extrinsics_sd, per_view_errors, flags,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));

  CameraCalibrationResult result;
  result.camera.width = width;
  result.camera.height = height;
  result.camera.fx = camera_matrix.at<double>(0, 0);
  result.camera.fy = camera_matrix.at<double>(1, 1);
  result.camera.cx = camera_matrix.at<double>(0, 2);
  result.camera.cy = camera_matrix.at<double>(1, 2);
  for (int i = 0; i < static_cast<int>(distortion.total()); ++i)
    result.camera.distortion.push_back(distortion.at<double>(i));
  result.rms_px = rms;
  // stdDeviationsIntrinsics: fx, fy, cx, cy, then the distortion coefficients.
  if (intrinsics_sd.total() >= 4)
    result.principal_point_sd_px =
        Eigen::Vector2d(intrinsics_sd.at<double>(2), intrinsics_sd.at<double>(3));

  std::vector<Eigen::Vector3d> normals;
  for (std::size_t v = 0; v < views.size(); ++v) {
    result.view_names.push_back(views[v].name);
    cv::Matx33d r;
    cv::Rodrigues(rvecs[v], r);
    Eigen::Matrix3d rotation;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) rotation(i, j) = r(i, j);
    Rigid3 board_to_camera = Rigid3::Identity();
    board_to_camera.linear() = rotation;
    board_to_camera.translation() =
        Eigen::Vector3d(tvecs[v].at<double>(0), tvecs[v].at<double>(1), tvecs[v].at<double>(2));
    result.board_to_camera.push_back(board_to_camera);
    normals.push_back(rotation.col(2));
    result.max_tilt_deg =
        std::max(result.max_tilt_deg,
                 DegreesFromRadians(std::acos(std::clamp(std::abs(rotation(2, 2)), 0.0, 1.0))));

    std::vector<cv::Point2f> projected;
    cv::projectPoints(object_points[v], rvecs[v], tvecs[v], camera_matrix, distortion, projected);
    double sum = 0;
    for (std::size_t i = 0; i < projected.size(); ++i) {
      const cv::Point2f d = projected[i] - image_points[v][i];
      sum += d.x * d.x + d.y * d.y;
    }
    result.per_image_px.push_back(std::sqrt(sum / projected.size()));
  }
  for (std::size_t a = 0; a < normals.size(); ++a)
    for (std::size_t b = a + 1; b < normals.size(); ++b)
      result.tilt_spread_deg = std::max(
          result.tilt_spread_deg,
          DegreesFromRadians(std::acos(std::clamp(normals[a].dot(normals[b]), -1.0, 1.0))));
  if (result.tilt_spread_deg < options.min_tilt_spread_deg)
    throw RefusedInput(
        "camera calibration: the board is seen at nearly the same angle in every "
        "view (normals differ by at most " +
        Degrees(result.tilt_spread_deg) + " degrees, at least " +
        Degrees(options.min_tilt_spread_deg) + " needed): tilt it left, right, up and down");
  return result;
}

std::string FormatIntrinsicsJson(const CameraCalibrationResult& result) {
  nlohmann::ordered_json json;
  json["fx"] = result.camera.fx;
  json["fy"] = result.camera.fy;
  json["cx"] = result.camera.cx;
  json["cy"] = result.camera.cy;
  json["distortion"] = result.camera.distortion;
  json["rms_px"] = result.rms_px;
  json["per_image_px"] = result.per_image_px;
  json["width"] = result.camera.width;
  json["height"] = result.camera.height;
  json["principal_point_sd_px"] = {result.principal_point_sd_px.x(),
                                   result.principal_point_sd_px.y()};
  return json.dump(2) + "\n";
}

std::optional<std::filesystem::path> SaveIntrinsics(const std::filesystem::path& path,
                                                    const CameraCalibrationResult& result) {
  return WriteFileAtomically(path, FormatIntrinsicsJson(result), /*keep_previous=*/true);
}

PinholeCamera LoadIntrinsics(const std::filesystem::path& path) {
  const ConfigNode root = LoadConfigFile(path);
  PinholeCamera camera;
  camera.fx = root.Required<double>("fx", Positive());
  camera.fy = root.Required<double>("fy", Positive());
  camera.cx = root.Required<double>("cx");
  camera.cy = root.Required<double>("cy");
  camera.distortion = root.Optional<std::vector<double>>("distortion", {});
  const std::size_t n = camera.distortion.size();
  if (n != 0 && n != 4 && n != 5 && n != 8 && n != 12 && n != 14)
    root.FailAt(
        "distortion",
        "expected 0, 4, 5, 8, 12 or 14 coefficients (OpenCV's order), found " + std::to_string(n));
  for (double value : camera.distortion)
    if (!std::isfinite(value)) root.FailAt("distortion", "coefficients must be finite");
  root.Optional<double>("rms_px", 0.0);
  root.Optional<std::vector<double>>("per_image_px", {});
  camera.width = root.Optional<int>("width", 0, AtLeast(0));
  camera.height = root.Optional<int>("height", 0, AtLeast(0));
  root.Optional<std::vector<double>>("principal_point_sd_px", {});  // the server's (optional)
  root.RejectUnknownKeys();
  return camera;
}

}  // namespace ostnav::calibration
