// The ROI scheduler (server/devices/camera/roi_scheduler.h) inside the camera device: on rendered
// frames of a moving plate, detection in predicted regions gives the same poses as full-frame
// detection; a body entering the view is found within full_frame_every frames; a lost body makes
// the next frame a full-frame search; regions merge and stay inside the image.

#include "camera_test_support.h"
#include "server/devices/camera/camera_device.h"
#include "server/devices/camera/roi_scheduler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace ostnav {
namespace {

using camera_test::RotationErrorDeg;
using camera_test::TranslationError;

TagLayout Plate(const std::string& name, int first_id, double size_mm = 40) {
  TagLayout layout;
  layout.body = name;
  int id = first_id;
  for (double x : {-35.0, 35.0})
    for (double y : {-35.0, 35.0}) {
      TagPlacement tag;
      tag.id = id++;
      tag.size_mm = size_mm;
      tag.tag_to_body.translation() = Eigen::Vector3d(x, y, 0);
      layout.tags.push_back(tag);
    }
  return layout;
}

sim::SimTagBody SimBody(const TagLayout& layout, const Rigid3& body_to_camera) {
  sim::SimTagBody body;
  body.name = layout.body;
  for (const TagPlacement& tag : layout.tags)
    body.tags.push_back({tag.id, tag.size_mm, tag.tag_to_body});
  body.body_to_camera = body_to_camera;
  return body;
}

server::CameraImage ToImage(const sim::RenderedFrame& frame, double time_s) {
  server::CameraImage image;
  image.width = frame.image.width;
  image.height = frame.image.height;
  image.pixels = frame.image.pixels;
  image.timestamp_s = time_s;
  return image;
}

// A plate sweeping across the view and turning, about 4 mm and 0.6 degrees per frame.
Rigid3 SweepPose(int k) {
  return camera_test::TiltedPose(520 + 2.0 * k, 20 + 0.6 * k, 40 + 2.0 * k,
                                 Eigen::Vector3d(-60 + 4.0 * k, 25 - 1.5 * k, 0));
}

// A test double for the source: the device under test is driven by Process() here.
class NoSource : public server::CameraFrameSource {
 public:
  std::optional<server::CameraImage> Next() override { return std::nullopt; }
  bool Finished() const override { return true; }
};

server::CameraDeviceOptions Options(std::vector<TagLayout> bodies, bool roi,
                                    int full_frame_every = 10) {
  server::CameraDeviceOptions options;
  options.name = "CamA";
  options.camera_frame = "CamA";
  options.intrinsics = camera_test::IntrinsicsOf(camera_test::TestCamera());
  options.bodies = std::move(bodies);
  options.roi.enabled = roi;
  options.roi.full_frame_every = full_frame_every;
  options.roi.margin_px = 40;
  return options;
}

TEST(CameraRoi, RegionPosesEqualFullFramePosesOnAMovingPlate) {
  const TagLayout plate = Plate("Reference", 20);
  server::CameraDevice roi(Options({plate}, true), std::make_unique<NoSource>());
  server::CameraDevice full(Options({plate}, false), std::make_unique<NoSource>());
  sim::TagRenderer renderer(camera_test::TestCamera());
  constexpr int kFrames = 24;
  double worst_mm = 0, worst_deg = 0, worst_truth_mm = 0;
  int compared = 0;
  for (int k = 0; k < kFrames; ++k) {
    sim::RenderOptions render;
    render.seed = 900 + k;
    const Rigid3 truth = SweepPose(k);
    const server::CameraImage image =
        ToImage(renderer.Render({SimBody(plate, truth)}, render), 0.033 * k);
    const TimedPose a = roi.Process(image).samples.at(0).pose;
    const TimedPose b = full.Process(image).samples.at(0).pose;
    ASSERT_TRUE(b.ok()) << "full frame lost the plate at frame " << k;
    ASSERT_TRUE(a.ok()) << "regions lost the plate at frame " << k;
    worst_mm = std::max(worst_mm, TranslationError(a.transform, b.transform));
    worst_deg = std::max(worst_deg, RotationErrorDeg(a.transform, b.transform));
    worst_truth_mm = std::max(worst_truth_mm, TranslationError(a.transform, truth));
    ++compared;
  }
  EXPECT_EQ(compared, kFrames);
  // Same pixels, same detector; only the library's threshold tiles at a region's border see
  // fewer neighbours, which moves a corner by hundredths of a pixel (measured: 0.029 mm and
  // 0.017 degrees at most over these frames, against about 0.3 mm of error to the truth).
  EXPECT_LT(worst_mm, 0.06) << "worst translation difference ROI vs full frame";
  EXPECT_LT(worst_deg, 0.04) << "worst rotation difference ROI vs full frame";
  EXPECT_LT(worst_truth_mm, 1.5) << "worst error against the rendered truth";
  // Most frames searched regions only: the first and every tenth were full.
  const server::RoiStatistics stats = roi.roi().statistics();
  EXPECT_EQ(stats.frames, static_cast<std::uint64_t>(kFrames));
  EXPECT_EQ(stats.full_frames, 3u);  // frames 0, 10, 20
  EXPECT_GT(stats.region_pixel_fraction, 0.0);
  EXPECT_LT(stats.region_pixel_fraction, 0.5);
}

TEST(CameraRoi, ACoarseFullFrameSearchKeepsTheDetectorsAccuracy) {
  // Every frame a full-frame one (full_frame_every 1), found at decimation 4 and measured at the
  // detector's 2 in regions around what was found: the poses equal a plain full-frame search's.
  const TagLayout plate = Plate("Reference", 20);
  server::CameraDeviceOptions coarse_options = Options({plate}, true, 1);
  coarse_options.roi.search_decimation = 4;
  server::CameraDevice coarse(coarse_options, std::make_unique<NoSource>());
  server::CameraDevice full(Options({plate}, false), std::make_unique<NoSource>());
  sim::TagRenderer renderer(camera_test::TestCamera());
  double worst_mm = 0, worst_deg = 0;
  for (int k = 0; k < 12; ++k) {
    sim::RenderOptions render;
    render.seed = 700 + k;
    const server::CameraImage image =
        ToImage(renderer.Render({SimBody(plate, SweepPose(2 * k))}, render), 0.033 * k);
    const TimedPose a = coarse.Process(image).samples.at(0).pose;
    const TimedPose b = full.Process(image).samples.at(0).pose;
    ASSERT_TRUE(b.ok()) << "full frame lost the plate at frame " << k;
    ASSERT_TRUE(a.ok()) << "the coarse search lost the plate at frame " << k;
    worst_mm = std::max(worst_mm, TranslationError(a.transform, b.transform));
    worst_deg = std::max(worst_deg, RotationErrorDeg(a.transform, b.transform));
  }
  // The same tolerances as regions against full frames (the same region-border effect).
  EXPECT_LT(worst_mm, 0.06);
  EXPECT_LT(worst_deg, 0.04);
  EXPECT_EQ(coarse.roi().statistics().full_frames, 12u);
}

TEST(CameraRoi, ABodyEnteringTheViewIsFoundWithinFullFrameEveryFrames) {
  const TagLayout reference = Plate("Reference", 20);
  const TagLayout pointer = Plate("Pointer", 40, 30);
  const Rigid3 reference_pose = camera_test::TiltedPose(600, 20, 30, {-90, 0, 0});
  const Rigid3 pointer_pose = camera_test::TiltedPose(500, 15, 200, {110, 20, 0});
  constexpr int kEvery = 5;
  sim::TagRenderer renderer(camera_test::TestCamera());
  for (int enters_at : {2, 6, 9}) {
    server::CameraDevice device(Options({reference, pointer}, true, kEvery),
                                std::make_unique<NoSource>());
    int found_at = -1;
    for (int k = 0; k < enters_at + kEvery + 1 && found_at < 0; ++k) {
      std::vector<sim::SimTagBody> bodies = {SimBody(reference, reference_pose)};
      if (k >= enters_at) bodies.push_back(SimBody(pointer, pointer_pose));
      sim::RenderOptions render;
      render.seed = 100 + k;
      const server::DeviceFrame frame =
          device.Process(ToImage(renderer.Render(bodies, render), 0.033 * k));
      ASSERT_TRUE(frame.samples.at(0).pose.ok()) << "the reference at frame " << k;
      const auto& p = frame.samples.at(1).pose;
      if (k < enters_at) {
        EXPECT_EQ(p.status, PoseStatus::kMissing);
      }
      if (p.ok()) {
        found_at = k;
        EXPECT_LT(TranslationError(p.transform, pointer_pose), 1.5);
      }
    }
    ASSERT_GE(found_at, enters_at) << "entering at " << enters_at;
    EXPECT_LT(found_at - enters_at, kEvery) << "entering at " << enters_at;
    // Found by the periodic full-frame search: frames 0, 5, 10 are full.
    EXPECT_EQ(found_at % kEvery, 0) << "entering at " << enters_at;
  }
}

TEST(CameraRoi, ALostBodyMakesTheNextFrameAFullFrameSearch) {
  const TagLayout plate = Plate("Reference", 20);
  server::RoiSchedulerOptions options;
  options.full_frame_every = 100;
  server::RoiScheduler scheduler(options, camera_test::IntrinsicsOf(camera_test::TestCamera()),
                                 {plate});
  const Rigid3 pose = camera_test::TiltedPose(600, 20, 30);
  server::DetectionPlan plan = scheduler.Plan(0.0, 640, 480);
  EXPECT_TRUE(plan.full_frame);
  EXPECT_STREQ(plan.reason, "first frame");
  scheduler.Observe(0, 0.0, pose);
  plan = scheduler.Plan(0.033, 640, 480);
  EXPECT_FALSE(plan.full_frame);
  ASSERT_EQ(plan.regions.size(), 1u);  // the four tags' regions overlap: merged into one
  // The region holds every predicted corner with the margin, and starts on the alignment grid.
  const server::PixelRegion& r = plan.regions[0];
  EXPECT_EQ(r.x % options.alignment_px, 0);
  EXPECT_EQ(r.y % options.alignment_px, 0);
  sim::TagRenderer renderer(camera_test::TestCamera());
  for (const TagPlacement& tag : plate.tags)
    for (const Eigen::Vector3d& c : plate.CornersInBody(tag)) {
      const Eigen::Vector2d px = renderer.Project(pose * c);
      EXPECT_GE(px.x(), r.x + options.margin_px - 1);
      EXPECT_LE(px.x(), r.x + r.width - options.margin_px + 1);
      EXPECT_GE(px.y(), r.y + options.margin_px - 1);
      EXPECT_LE(px.y(), r.y + r.height - options.margin_px + 1);
    }
  scheduler.Observe(0, 0.033, std::nullopt);  // not found in its region
  plan = scheduler.Plan(0.066, 640, 480);
  EXPECT_TRUE(plan.full_frame);
  EXPECT_STREQ(plan.reason, "body lost");
  scheduler.Observe(0, 0.066, std::nullopt);  // not in the full frame either: forgotten
  plan = scheduler.Plan(0.1, 640, 480);
  EXPECT_FALSE(plan.full_frame);
  EXPECT_TRUE(plan.regions.empty());
  EXPECT_FALSE(scheduler.Predict(0, 0.1).has_value());
}

TEST(CameraRoi, PredictionFollowsConstantVelocityAndAges) {
  server::RoiSchedulerOptions options;
  options.max_prediction_age_s = 0.5;
  server::RoiScheduler scheduler(options, camera_test::IntrinsicsOf(camera_test::TestCamera()),
                                 {Plate("Reference", 20)});
  scheduler.Plan(0.0, 640, 480);
  scheduler.Observe(0, 0.0, camera_test::TiltedPose(600, 10, 0, {0, 0, 0}));
  scheduler.Plan(0.1, 640, 480);
  scheduler.Observe(0, 0.1, camera_test::TiltedPose(600, 12, 0, {10, 0, 0}));
  const std::optional<Rigid3> ahead = scheduler.Predict(0, 0.2);
  ASSERT_TRUE(ahead.has_value());
  EXPECT_LT(TranslationError(*ahead, camera_test::TiltedPose(600, 14, 0, {20, 0, 0})), 0.5);
  EXPECT_LT(RotationErrorDeg(*ahead, camera_test::TiltedPose(600, 14, 0, {20, 0, 0})), 0.01);
  EXPECT_FALSE(scheduler.Predict(0, 0.7).has_value());  // older than the age limit
}

TEST(CameraRoi, RegionsMergeUntilNoneOverlapAndOptionsAreChecked) {
  const std::vector<server::PixelRegion> merged = server::MergeOverlappingRegions(
      {{0, 0, 10, 10}, {50, 50, 10, 10}, {5, 5, 10, 10}, {14, 14, 40, 40}, {100, 0, 5, 5}});
  ASSERT_EQ(merged.size(), 2u);
  EXPECT_EQ(merged[0].x, 0);
  EXPECT_EQ(merged[0].width, 60);
  EXPECT_EQ(merged[0].height, 60);
  EXPECT_EQ(merged[1].x, 100);
  server::RoiSchedulerOptions bad;
  bad.full_frame_every = 0;
  EXPECT_THROW(server::RoiScheduler(bad, {}, {}), std::invalid_argument);
}

}  // namespace
}  // namespace ostnav
