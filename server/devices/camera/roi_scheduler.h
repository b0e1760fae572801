#pragma once
// Where a camera looks for tags in its next frame. A full 1080p search at decimation 2 takes
// about 33 ms, more than a frame's budget (15 ms), but a tag that was just seen is almost where
// it was: so most frames search only the regions around each tracked body's tags, projected from
// its pose predicted to the frame's time (constant velocity on SE(3) from its last two poses),
// grown by margin_px. A full-frame search runs every full_frame_every frames, and on the frame
// after a tracked body is lost, so tags that enter the view (or a body that moved further than
// the margin) are found within full_frame_every frames.
//
//   RoiScheduler scheduler(options, intrinsics, layouts);
//   const DetectionPlan plan = scheduler.Plan(image.timestamp_s, image.width, image.height);
//   tags = plan.full_frame ? detector.Detect(view) : detector.DetectInRegions(view, plan.regions);
//   for each body b: scheduler.Observe(b, image.timestamp_s, pose_or_nullopt);
//
// Regions start on multiples of alignment_px, so the library's decimated image and its
// threshold tiles fall on the same pixels as in a full-frame search and the corners agree.

#include "core/rigid_transform.h"
#include "core/tag_layout.h"
#include "server/devices/camera/camera_intrinsics.h"
#include "server/devices/camera/tag_detector.h"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ostnav::server {

struct RoiSchedulerOptions {
  bool enabled = true;        // false: every frame is a full-frame search
  int full_frame_every = 10;  // a full-frame search at least every this many frames
  int margin_px = 40;         // around each predicted tag's bounding box
  // A body not seen for longer than this has no prediction (it is searched for by full frames).
  double max_prediction_age_s = 0.5;
  // Region origins are multiples of this: 4 x the decimation keeps the library's 4x4 threshold
  // tiles of the decimated image where a full-frame search has them.
  int alignment_px = 8;
  // 0: a full-frame search detects at the detector's decimation. Above it (3 or 4): the full
  // frame is only searched for tags at this coarser decimation (a fraction of the cost), and the
  // tags found are then detected again in regions at the detector's decimation, so every pose
  // keeps its accuracy. Tags too small for the coarse search are not found new.
  double search_decimation = 0;
};

struct DetectionPlan {
  bool full_frame = true;
  std::vector<PixelRegion> regions;  // when not full_frame; empty when nothing is tracked
  const char* reason =
      "first frame";  // "first frame", "periodic", "body lost", "disabled", "regions"
};

struct RoiStatistics {
  std::uint64_t frames = 0;
  std::uint64_t full_frames = 0;
  double region_pixel_fraction = 0;  // mean fraction of the image searched in region frames
};

class RoiScheduler {
 public:
  // Throws std::invalid_argument for full_frame_every < 1, a negative margin or alignment < 1.
  RoiScheduler(RoiSchedulerOptions options, CameraIntrinsics intrinsics,
               std::vector<TagLayout> bodies);

  // The search for a frame taken at time_s, of width x height pixels.
  DetectionPlan Plan(double time_s, int width, int height);

  // What the frame's detection gave for body `body` (index into the layouts): its pose when it
  // was tracked, nullopt when not. Call once per body after each Plan.
  void Observe(std::size_t body, double time_s, const std::optional<Rigid3>& body_to_camera);

  // Where body `body` is expected at time_s, if it is tracked.
  std::optional<Rigid3> Predict(std::size_t body, double time_s) const;

  RoiStatistics statistics() const;
  const RoiSchedulerOptions& options() const { return options_; }

 private:
  struct Track {
    std::optional<Rigid3> last;  // body_to_camera
    double last_s = 0;
    std::optional<Rigid3> previous;
    double previous_s = 0;
    bool searched = false;  // the current plan looked for it in regions
  };

  void AddRegionsOf(std::size_t body, const Rigid3& body_to_camera, int width, int height,
                    std::vector<PixelRegion>& regions) const;

  RoiSchedulerOptions options_;
  CameraIntrinsics intrinsics_;
  std::vector<TagLayout> bodies_;
  std::vector<Track> tracks_;
  int frames_since_full_ = 0;
  bool first_ = true;
  bool lost_ = false;         // a body searched in regions was not found: the next frame is full
  bool current_full_ = true;  // the last plan was a full-frame search
  std::uint64_t frames_ = 0;
  std::uint64_t full_frames_ = 0;
  double region_fraction_sum_ = 0;
};

// Overlapping rectangles joined into their bounding rectangles, until none overlap.
std::vector<PixelRegion> MergeOverlappingRegions(std::vector<PixelRegion> regions);

}  // namespace ostnav::server
