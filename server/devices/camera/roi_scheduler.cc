#include "server/devices/camera/roi_scheduler.h"

#include "core/pose_covariance.h"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ostnav::server {
namespace {

bool Overlap(const PixelRegion& a, const PixelRegion& b) {
  return a.x < b.x + b.width && b.x < a.x + a.width && a.y < b.y + b.height && b.y < a.y + a.height;
}

PixelRegion Union(const PixelRegion& a, const PixelRegion& b) {
  const int x0 = std::min(a.x, b.x), y0 = std::min(a.y, b.y);
  const int x1 = std::max(a.x + a.width, b.x + b.width);
  const int y1 = std::max(a.y + a.height, b.y + b.height);
  return {x0, y0, x1 - x0, y1 - y0};
}

int FloorTo(int value, int step) {
  return static_cast<int>(std::floor(static_cast<double>(value) / step)) * step;
}

int CeilTo(int value, int step) {
  return static_cast<int>(std::ceil(static_cast<double>(value) / step)) * step;
}

}  // namespace

std::vector<PixelRegion> MergeOverlappingRegions(std::vector<PixelRegion> regions) {
  bool merged = true;
  while (merged) {
    merged = false;
    for (std::size_t i = 0; i < regions.size() && !merged; ++i)
      for (std::size_t j = i + 1; j < regions.size() && !merged; ++j)
        if (Overlap(regions[i], regions[j])) {
          regions[i] = Union(regions[i], regions[j]);
          regions.erase(regions.begin() + static_cast<std::ptrdiff_t>(j));
          merged = true;
        }
  }
  return regions;
}

RoiScheduler::RoiScheduler(RoiSchedulerOptions options, CameraIntrinsics intrinsics,
                           std::vector<TagLayout> bodies)
    : options_(options),
      intrinsics_(std::move(intrinsics)),
      bodies_(std::move(bodies)),
      tracks_(bodies_.size()) {
  if (options_.full_frame_every < 1)
    throw std::invalid_argument("ROI scheduler: full_frame_every must be at least 1");
  if (options_.margin_px < 0) throw std::invalid_argument("ROI scheduler: margin_px must be >= 0");
  if (options_.alignment_px < 1)
    throw std::invalid_argument("ROI scheduler: alignment_px must be at least 1");
}

std::optional<Rigid3> RoiScheduler::Predict(std::size_t body, double time_s) const {
  const Track& track = tracks_.at(body);
  if (!track.last || time_s - track.last_s > options_.max_prediction_age_s) return std::nullopt;
  if (!track.previous) return track.last;
  const double step = track.last_s - track.previous_s;
  if (!(step > 0) || step > options_.max_prediction_age_s) return track.last;
  // Constant velocity: the last step's motion (in the camera frame), scaled to the time ahead.
  const PoseTangent last_step = Se3Log(*track.last * track.previous->inverse());
  const double ahead = std::clamp((time_s - track.last_s) / step, 0.0, 3.0);
  return Rigid3(Se3Exp(last_step * ahead) * *track.last);
}

void RoiScheduler::AddRegionsOf(std::size_t body, const Rigid3& body_to_camera, int width,
                                int height, std::vector<PixelRegion>& regions) const {
  const TagLayout& layout = bodies_[body];
  const Eigen::Matrix3d rotation = body_to_camera.linear();
  const Eigen::Vector3d translation = body_to_camera.translation();
  const cv::Matx33d k(intrinsics_.fx, 0, intrinsics_.cx, 0, intrinsics_.fy, intrinsics_.cy, 0, 0,
                      1);
  for (const TagPlacement& tag : layout.tags) {
    std::vector<cv::Point3d> corners;
    bool in_front = true;
    for (const Eigen::Vector3d& c : layout.CornersInBody(tag)) {
      const Eigen::Vector3d p = rotation * c + translation;
      if (p.z() <= 1.0) in_front = false;
      corners.emplace_back(p.x(), p.y(), p.z());
    }
    if (!in_front) continue;
    std::vector<cv::Point2d> pixels;
    cv::projectPoints(corners, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, intrinsics_.distortion,
                      pixels);
    double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
    for (const cv::Point2d& p : pixels) {
      x0 = std::min(x0, p.x);
      y0 = std::min(y0, p.y);
      x1 = std::max(x1, p.x);
      y1 = std::max(y1, p.y);
    }
    if (!std::isfinite(x0) || !std::isfinite(x1) || !std::isfinite(y0) || !std::isfinite(y1))
      continue;
    const double m = options_.margin_px;
    // Clip to the image first (a far-off prediction must not make huge integers), then align.
    const int left =
        FloorTo(static_cast<int>(std::clamp(x0 - m, 0.0, double(width))), options_.alignment_px);
    const int top =
        FloorTo(static_cast<int>(std::clamp(y0 - m, 0.0, double(height))), options_.alignment_px);
    const int right =
        std::min(CeilTo(static_cast<int>(std::ceil(std::clamp(x1 + m, 0.0, double(width)))),
                        options_.alignment_px),
                 width);
    const int bottom =
        std::min(CeilTo(static_cast<int>(std::ceil(std::clamp(y1 + m, 0.0, double(height)))),
                        options_.alignment_px),
                 height);
    if (right - left < 16 || bottom - top < 16) continue;  // outside the image
    regions.push_back({left, top, right - left, bottom - top});
  }
}

DetectionPlan RoiScheduler::Plan(double time_s, int width, int height) {
  DetectionPlan plan;
  ++frames_;
  for (Track& track : tracks_) track.searched = false;
  if (!options_.enabled) {
    plan.reason = "disabled";
  } else if (first_) {
    plan.reason = "first frame";
  } else if (lost_) {
    plan.reason = "body lost";
  } else if (frames_since_full_ + 1 >= options_.full_frame_every) {
    plan.reason = "periodic";
  } else {
    plan.full_frame = false;
    plan.reason = "regions";
    std::vector<PixelRegion> regions;
    for (std::size_t b = 0; b < bodies_.size(); ++b) {
      const std::optional<Rigid3> predicted = Predict(b, time_s);
      if (!predicted) continue;
      tracks_[b].searched = true;
      AddRegionsOf(b, *predicted, width, height, regions);
    }
    plan.regions = MergeOverlappingRegions(std::move(regions));
  }
  first_ = false;
  lost_ = false;
  current_full_ = plan.full_frame;
  if (plan.full_frame) {
    frames_since_full_ = 0;
    ++full_frames_;
  } else {
    ++frames_since_full_;
    double area = 0;
    for (const PixelRegion& r : plan.regions) area += double(r.width) * r.height;
    if (width > 0 && height > 0) region_fraction_sum_ += area / (double(width) * height);
  }
  return plan;
}

void RoiScheduler::Observe(std::size_t body, double time_s,
                           const std::optional<Rigid3>& body_to_camera) {
  Track& track = tracks_.at(body);
  if (body_to_camera) {
    if (track.last && time_s > track.last_s) {
      track.previous = track.last;
      track.previous_s = track.last_s;
    } else if (!track.last) {
      track.previous.reset();
    }
    track.last = body_to_camera;
    track.last_s = time_s;
    return;
  }
  // Searched for in regions and not found: occluded, or moved beyond the margin; the next
  // (full) frame tells which. Not found in a full frame: it is not in view, forget it until a
  // full frame finds it again.
  if (track.searched) lost_ = true;
  if (current_full_ || (track.last && time_s - track.last_s > options_.max_prediction_age_s))
    track.last.reset();
  track.previous.reset();  // its velocity is no longer known
}

RoiStatistics RoiScheduler::statistics() const {
  RoiStatistics s;
  s.frames = frames_;
  s.full_frames = full_frames_;
  const std::uint64_t region_frames = frames_ - full_frames_;
  s.region_pixel_fraction = region_frames ? region_fraction_sum_ / double(region_frames) : 0;
  return s;
}

}  // namespace ostnav::server
