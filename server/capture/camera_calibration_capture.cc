#include "server/capture/camera_calibration_capture.h"

#include "core/clock.h"
#include "core/logging.h"
#include "core/refused_input.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace ostnav::server {
namespace {

constexpr double kDegreesPerRadian = 180.0 / 3.14159265358979323846;
// Below this many views the solver cannot be trusted, whatever the technician asked for.
constexpr int kMinCalibrationViews = 10;

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * kDegreesPerRadian;
}

// The board's normal (its z axis) in the camera frame, from its pose through `k` (IPPE: the
// board is planar). Distortion is left out when the guess has none.
std::optional<Eigen::Vector3d> BoardNormal(const CameraIntrinsics& k,
                                           const std::vector<Eigen::Vector3d>& board_points,
                                           const std::vector<Eigen::Vector2d>& pixels) {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (std::size_t i = 0; i < board_points.size(); ++i) {
    object.emplace_back(board_points[i].x(), board_points[i].y(), 0.0);
    image.emplace_back(pixels[i].x(), pixels[i].y());
  }
  const cv::Matx33d camera(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  cv::Mat distortion;
  if (!k.distortion.empty()) distortion = cv::Mat(k.distortion, true).reshape(1, 1);
  cv::Vec3d rvec, tvec;
  try {
    if (!cv::solvePnP(object, image, camera, distortion, rvec, tvec, false, cv::SOLVEPNP_IPPE)) {
      return std::nullopt;
    }
  } catch (const cv::Exception&) {
    return std::nullopt;
  }
  cv::Matx33d rotation;
  cv::Rodrigues(rvec, rotation);
  return Eigen::Vector3d(rotation(0, 2), rotation(1, 2), rotation(2, 2));
}

std::string ViewName(int index) {
  std::string name = index < 10 ? "view_0" : "view_";
  name += std::to_string(index);
  name += ".png";
  return name;
}

}  // namespace

CameraCalibrationCapture::CameraCalibrationCapture(CameraCaptureSpec spec, CameraDevice* device)
    : spec_(std::move(spec)), device_(device) {
  if (spec_.wanted_views < 1)
    throw std::invalid_argument("camera capture: wanted views must be >= 1");
  board_points_ = calibration::BoardPoints(spec_.board);
  if (board_points_.empty()) throw std::invalid_argument("camera capture: the board has no points");
  progress_.wanted = spec_.wanted_views;
  worker_ = std::thread([this] { Work(); });
  if (device_) device_->SetImageObserver([this](const CameraImage& image) { OnImage(image); });
}

CameraCalibrationCapture::~CameraCalibrationCapture() {
  StopObserving();
}

void CameraCalibrationCapture::StopObserving() {
  if (device_) {
    device_->SetImageObserver(nullptr);  // no call into this capture once it returns
    device_ = nullptr;
  }
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void CameraCalibrationCapture::OnImage(const CameraImage& image) {
  {
    std::lock_guard lock(mutex_);
    if (stop_ || progress_.complete()) return;
    latest_ = image;
  }
  wake_.notify_all();
}

bool CameraCalibrationCapture::WaitIdle(double timeout_s) const {
  std::unique_lock lock(mutex_);
  return wake_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                        [&] { return stop_ || (!latest_ && !busy_); });
}

void CameraCalibrationCapture::Work() {
  while (true) {
    CameraImage image;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || latest_.has_value(); });
      if (stop_) return;
      image = std::move(*latest_);
      latest_.reset();
      busy_ = true;
    }
    try {
      Look(image);
    } catch (const std::exception& e) {
      // A frame that cannot be searched (a malformed image) is skipped, never the capture's end.
      OSTNAV_LOG_WARNING("camera capture " << spec_.camera << ": frame skipped: " << e.what());
    }
    {
      std::lock_guard lock(mutex_);
      busy_ = false;
    }
    wake_.notify_all();
  }
}

void CameraCalibrationCapture::Look(const CameraImage& image) {
  calibration::GrayImage grey;
  grey.width = image.width;
  grey.height = image.height;
  grey.pixels = image.pixels;
  {
    std::lock_guard lock(mutex_);
    ++progress_.frames;
    if (width_ == 0) {
      width_ = image.width;
      height_ = image.height;
    }
    if (image.width != width_ || image.height != height_) {
      ++progress_.not_found;
      progress_.board_seen = false;
      std::ostringstream reason;
      reason << "the frame is " << image.width << "x" << image.height << ", the first was "
             << width_ << "x" << height_;
      progress_.last_reason = reason.str();
      return;
    }
  }
  const calibration::BoardObservation found = calibration::DetectBoard(spec_.board, grey);
  if (!found.found) {
    std::lock_guard lock(mutex_);
    ++progress_.not_found;
    progress_.board_seen = false;
    progress_.last_reason = found.reason;
    return;
  }

  calibration::CameraCalibrationView view;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < found.point_ids.size(); ++i) {
    view.board_points.push_back(board_points_.at(static_cast<std::size_t>(found.point_ids[i])));
    view.pixels.push_back(found.pixels[i]);
    centre += found.pixels[i];
  }
  centre /= static_cast<double>(found.pixels.size());
  CameraIntrinsics guess = spec_.guess;
  if (!(guess.fx > 0) || !(guess.fy > 0)) {
    guess = CameraIntrinsics{};
    guess.fx = guess.fy = image.width;
    guess.cx = (image.width - 1) / 2.0;
    guess.cy = (image.height - 1) / 2.0;
  }
  const std::optional<Eigen::Vector3d> normal = BoardNormal(guess, view.board_points, view.pixels);

  std::filesystem::path png;  // the view's file, written once the lock is released
  {
    std::lock_guard lock(mutex_);
    if (!TakeView(image, normal, centre, view)) return;
    if (!spec_.images_folder.empty()) png = spec_.images_folder / views_.back().name;
  }
  // Outside the lock: a PNG of a camera frame takes a few milliseconds, which OnImage (the camera
  // thread) and Progress must not wait for. `image` is this worker's own copy of the frame, and
  // WaitIdle and Finish wait for this step to end, so the file is whole when they return.
  if (!png.empty()) WriteView(image, png);
}

bool CameraCalibrationCapture::TakeView(const CameraImage& image,
                                        const std::optional<Eigen::Vector3d>& normal,
                                        const Eigen::Vector2d& centre,
                                        calibration::CameraCalibrationView& view) {
  progress_.board_seen = true;
  progress_.last_reason.clear();
  if (progress_.complete()) return false;
  const double min_shift_px = spec_.min_shift_fraction * image.width;
  bool novel = normal.has_value();
  for (const TakenView& taken : taken_) {
    if (!novel) break;
    const bool turned = AngleDeg(*normal, taken.normal_in_camera) >= spec_.min_tilt_change_deg;
    const bool moved = (centre - taken.centre_px).norm() >= min_shift_px;
    novel = turned || moved;
  }
  if (!novel) {
    ++progress_.redundant;
    return false;
  }
  for (const TakenView& taken : taken_) {
    progress_.tilt_spread_deg =
        std::max(progress_.tilt_spread_deg, AngleDeg(*normal, taken.normal_in_camera));
  }
  progress_.max_tilt_deg =
      std::max(progress_.max_tilt_deg, AngleDeg(*normal, Eigen::Vector3d::UnitZ()));
  const int column = std::clamp(static_cast<int>(3 * centre.x() / image.width), 0, 2);
  const int row = std::clamp(static_cast<int>(3 * centre.y() / image.height), 0, 2);
  ++progress_.coverage[static_cast<std::size_t>(row * 3 + column)];
  taken_.push_back({*normal, centre});
  ++progress_.taken;
  view.name = ViewName(progress_.taken);
  views_.push_back(std::move(view));
  return true;
}

void CameraCalibrationCapture::WriteView(const CameraImage& image,
                                         const std::filesystem::path& png) const {
  try {
    std::filesystem::create_directories(png.parent_path());
    const cv::Mat frame(image.height, image.width, CV_8UC1,
                        const_cast<std::uint8_t*>(image.pixels.data()));
    if (!cv::imwrite(png.string(), frame)) {
      OSTNAV_LOG_WARNING("camera capture " << spec_.camera << ": cannot write " << png.string());
    }
  } catch (const std::exception& e) {
    OSTNAV_LOG_WARNING("camera capture " << spec_.camera << ": cannot write a view: " << e.what());
  }
}

CameraCaptureProgress CameraCalibrationCapture::Progress() const {
  std::lock_guard lock(mutex_);
  return progress_;
}

CameraCaptureResult CameraCalibrationCapture::Finish() {
  StopObserving();
  CameraCaptureResult result;
  std::vector<calibration::CameraCalibrationView> views;
  {
    std::lock_guard lock(mutex_);
    result.progress = progress_;
    result.width = width_;
    result.height = height_;
    views = views_;
  }
  const std::string board = calibration::ToString(spec_.board);
  if (result.progress.frames == 0) {
    std::string reason = "camera capture: no frame arrived from camera ";
    reason += spec_.camera;
    reason += ": is it streaming? (GetStatus shows its health)";
    throw RefusedInput(reason);
  }
  if (views.empty() && result.progress.redundant == 0) {
    std::string reason = "camera capture: the board ";
    reason += board;
    reason += " was not found in any of the ";
    reason += std::to_string(result.progress.frames);
    reason += " frames of ";
    reason += spec_.camera;
    if (!result.progress.last_reason.empty()) {
      reason += " (";
      reason += result.progress.last_reason;
      reason += ")";
    }
    reason += ": show the whole board to the camera, and check the board's size and kind";
    throw RefusedInput(reason);
  }
  calibration::CameraCalibrationOptions options;
  options.min_views = kMinCalibrationViews;
  result.calibration = calibration::CalibrateCamera(views, result.width, result.height, options);
  result.acceptable = result.calibration.rms_px <= kMaxAcceptableRmsPx;
  result.quality = result.acceptable ? "good" : "poor";
  if (!result.acceptable) {
    std::ostringstream reason;
    reason << "the RMS reprojection error is " << result.calibration.rms_px << " px (at most "
           << kMaxAcceptableRmsPx
           << " px): the board may not be flat or not the one given, or the views are blurred";
    result.quality_reason = reason.str();
  }
  return result;
}

}  // namespace ostnav::server
