// AprilTag camera pipeline cost per 1920x1080 frame: detection (decimation 2 and 3), detection +
// body pose, detection only in regions around the tags' predicted positions (the ROI scheme that
// keeps decimation-2 accuracy within budget: full-frame searches run at a lower rate to find new
// tags), the camera device's whole frame with and without the ROI scheduler on a moving
// sequence, and the fusion of three cameras' estimates. Frames are rendered once by the simulator:
// three 4-tag plates (40 mm tags) and six single 24 mm tags at 0.3-1 m, tilted 0-50 degrees.

#include "core/pose_covariance.h"
#include "server/devices/camera/body_pose.h"
#include "server/devices/camera/camera_device.h"
#include "server/devices/camera/camera_intrinsics.h"
#include "server/devices/camera/pose_fusion.h"
#include "server/devices/camera/tag_detector.h"
#include "sim/camera/tag_renderer.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>

namespace {

using namespace ostnav;

struct Scene {
  sim::SimCamera camera = sim::MakeHdWebcam();
  server::CameraIntrinsics intrinsics;
  std::vector<TagLayout> layouts;
  sim::RenderedFrame frame;
};

Rigid3 Pose(double x, double y, double z, double tilt_deg, double azimuth_deg) {
  const double az = RadiansFromDegrees(azimuth_deg);
  return FromRotationVector(
      Eigen::Vector3d(std::cos(az), std::sin(az), 0) * RadiansFromDegrees(tilt_deg),
      Eigen::Vector3d(x, y, z));
}

const Scene& TheScene() {
  static const Scene scene = [] {
    Scene s;
    s.intrinsics.fx = s.camera.fx;
    s.intrinsics.fy = s.camera.fy;
    s.intrinsics.cx = s.camera.cx;
    s.intrinsics.cy = s.camera.cy;
    s.intrinsics.distortion = s.camera.distortion;
    std::vector<sim::SimTagBody> bodies;
    const Rigid3 plate_poses[3] = {Pose(-220, -60, 600, 25, 30), Pose(150, 80, 450, 40, 200),
                                   Pose(380, -150, 900, 15, 110)};
    int id = 0;
    for (int p = 0; p < 3; ++p) {
      TagLayout layout;
      layout.body = "Plate" + std::to_string(p);
      sim::SimTagBody body;
      body.name = layout.body;
      body.body_to_camera = plate_poses[p];
      for (double x : {-35.0, 35.0})
        for (double y : {-35.0, 35.0}) {
          TagPlacement tag;
          tag.id = id++;
          tag.size_mm = 40;
          tag.tag_to_body.translation() = Eigen::Vector3d(x, y, 0);
          layout.tags.push_back(tag);
          body.tags.push_back({tag.id, tag.size_mm, tag.tag_to_body});
        }
      s.layouts.push_back(layout);
      bodies.push_back(body);
    }
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-1, 1), tilt(0, 50), az(0, 360), depth(300, 1000);
    for (int k = 0; k < 6; ++k) {
      const double z = depth(rng);
      sim::SimTagBody single;
      single.name = "Single" + std::to_string(k);
      single.tags.push_back({100 + k, 24, Rigid3::Identity()});
      single.body_to_camera = Pose(u(rng) * 0.5 * z, u(rng) * 0.28 * z, z, tilt(rng), az(rng));
      bodies.push_back(single);
    }
    sim::TagRenderer renderer(s.camera);
    sim::RenderOptions options;
    options.seed = 11;
    s.frame = renderer.Render(bodies, options);
    return s;
  }();
  return scene;
}

server::GrayImageView View(const sim::GrayImage& image) {
  return {image.pixels.data(), image.width, image.height, image.width};
}

void BM_DetectFullFrame(benchmark::State& state) {
  const Scene& scene = TheScene();
  server::TagDetectorOptions options;
  options.decimation = static_cast<double>(state.range(0));
  server::TagDetector detector(options);
  std::size_t found = 0;
  for (auto _ : state) {
    const auto tags = detector.Detect(View(scene.frame.image));
    found = tags.size();
    benchmark::DoNotOptimize(found);
  }
  state.counters["tags_found"] = static_cast<double>(found);
  state.counters["tags_rendered"] = static_cast<double>(scene.frame.tags.size());
}
BENCHMARK(BM_DetectFullFrame)->Arg(2)->Arg(3)->Unit(benchmark::kMillisecond);

void BM_DetectAndPoseFullFrame(benchmark::State& state) {
  const Scene& scene = TheScene();
  server::TagDetectorOptions options;
  options.decimation = static_cast<double>(state.range(0));
  server::TagDetector detector(options);
  for (auto _ : state) {
    const auto tags = detector.Detect(View(scene.frame.image));
    for (const auto& layout : scene.layouts) {
      auto pose = server::EstimateBodyPose(layout, tags, scene.intrinsics);
      benchmark::DoNotOptimize(pose);
    }
  }
}
BENCHMARK(BM_DetectAndPoseFullFrame)->Arg(2)->Arg(3)->Unit(benchmark::kMillisecond);

// Regions around where the tags were in the previous frame (here: the frame itself, as a tracker
// predicting a still scene would), each the tag's bounding box grown by half its size.
std::vector<server::PixelRegion> PredictedRegions(const std::vector<server::TagDetection>& tags) {
  std::vector<server::PixelRegion> regions;
  for (const auto& tag : tags) {
    double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
    for (const auto& c : tag.corners_px) {
      x0 = std::min(x0, c.x());
      y0 = std::min(y0, c.y());
      x1 = std::max(x1, c.x());
      y1 = std::max(y1, c.y());
    }
    const double grow = 0.5 * std::max(x1 - x0, y1 - y0);
    regions.push_back({static_cast<int>(x0 - grow), static_cast<int>(y0 - grow),
                       static_cast<int>(x1 - x0 + 2 * grow), static_cast<int>(y1 - y0 + 2 * grow)});
  }
  return regions;
}

void BM_DetectAndPoseInPredictedRegions(benchmark::State& state) {
  const Scene& scene = TheScene();
  server::TagDetectorOptions options;
  options.decimation = static_cast<double>(state.range(0));
  server::TagDetector detector(options);
  const auto regions = PredictedRegions(detector.Detect(View(scene.frame.image)));
  std::size_t found = 0;
  for (auto _ : state) {
    const auto tags = detector.DetectInRegions(View(scene.frame.image), regions);
    found = tags.size();
    for (const auto& layout : scene.layouts) {
      auto pose = server::EstimateBodyPose(layout, tags, scene.intrinsics);
      benchmark::DoNotOptimize(pose);
    }
  }
  state.counters["tags_found"] = static_cast<double>(found);
  state.counters["regions"] = static_cast<double>(regions.size());
}
BENCHMARK(BM_DetectAndPoseInPredictedRegions)->Arg(2)->Unit(benchmark::kMillisecond);

// The camera device's whole per-frame work (detection, every body's pose, the ROI scheduler)
// on a moving 1080p sequence: the three plates and six single tags move 2 mm per frame, played
// forth and back at 30 fps. Arg 1: regions around the predicted tags with a full-frame search
// every 10 frames (the default); Arg 0: every frame a full-frame search. Both at decimation 2.
struct Sequence {
  std::vector<TagLayout> bodies;  // the plates and the single tags, all tracked
  std::vector<server::CameraImage> frames;
};

const Sequence& TheSequence() {
  static const Sequence sequence = [] {
    Sequence q;
    const Scene& scene = TheScene();
    sim::TagRenderer renderer(scene.camera);
    std::vector<sim::SimTagBody> bodies;
    for (const TagLayout& layout : scene.layouts) {
      sim::SimTagBody body;
      body.name = layout.body;
      for (const TagPlacement& tag : layout.tags)
        body.tags.push_back({tag.id, tag.size_mm, tag.tag_to_body});
      bodies.push_back(body);
      q.bodies.push_back(layout);
    }
    // The same poses as the still scene, recovered from its ground truth (one tag per body).
    std::vector<Rigid3> start;
    for (const sim::SimTagBody& body : bodies)
      for (const sim::TagTruth& truth : scene.frame.tags)
        if (truth.id == body.tags[0].id)
          start.push_back(truth.tag_to_camera * body.tags[0].tag_to_body.inverse());
    for (const sim::TagTruth& truth : scene.frame.tags) {
      if (truth.id < 100) continue;
      TagLayout single;
      single.body = "Single" + std::to_string(truth.id);
      single.tags.push_back({truth.id, truth.size_mm, Rigid3::Identity()});
      q.bodies.push_back(single);
      sim::SimTagBody body;
      body.name = single.body;
      body.tags.push_back({truth.id, truth.size_mm, Rigid3::Identity()});
      bodies.push_back(body);
      start.push_back(truth.tag_to_camera);
    }
    constexpr int kFrames = 8;
    for (int k = 0; k < kFrames; ++k) {
      for (std::size_t b = 0; b < bodies.size(); ++b) {
        bodies[b].body_to_camera = start[b];
        bodies[b].body_to_camera.translation() += Eigen::Vector3d(2.0 * k, -1.0 * k, 0);
      }
      sim::RenderOptions options;
      options.supersampling = 2;
      options.seed = 40 + k;
      const sim::RenderedFrame frame = renderer.Render(bodies, options);
      server::CameraImage image;
      image.width = frame.image.width;
      image.height = frame.image.height;
      image.pixels = frame.image.pixels;
      q.frames.push_back(std::move(image));
    }
    return q;
  }();
  return sequence;
}

// No frames: the benchmark drives Process() itself.
class NoSource : public server::CameraFrameSource {
 public:
  std::optional<server::CameraImage> Next() override { return std::nullopt; }
  bool Finished() const override { return true; }
};

void BM_CameraDeviceFrame(benchmark::State& state) {
  const Scene& scene = TheScene();
  const Sequence& sequence = TheSequence();
  server::CameraDeviceOptions options;
  options.intrinsics = scene.intrinsics;
  options.bodies = sequence.bodies;
  // roi:0 every frame full; roi:1 regions with a full frame every 10th; roi:2 the same with the
  // full frames searched at decimation 4 (then measured at 2 in regions).
  options.roi.enabled = state.range(0) >= 1;
  if (state.range(0) == 2) options.roi.search_decimation = 4;
  server::CameraDevice device(options, std::make_unique<NoSource>());
  std::vector<server::CameraImage> frames = sequence.frames;  // stamped as they are played
  const int n = static_cast<int>(frames.size());
  std::int64_t k = 0;
  std::size_t ok = 0, samples = 0;
  for (auto _ : state) {
    // Forth and back: 0 1 ... n-1 n-2 ... 1 0 1 ...
    const int period = 2 * (n - 1);
    const int phase = static_cast<int>(k % period);
    server::CameraImage& image = frames[phase < n ? phase : period - phase];
    image.timestamp_s = static_cast<double>(k) / 30.0;
    const server::DeviceFrame frame = device.Process(image);
    for (const auto& sample : frame.samples) ok += sample.pose.ok();
    samples += frame.samples.size();
    ++k;
  }
  const server::RoiStatistics roi = device.roi().statistics();
  state.counters["bodies_ok_fraction"] = samples ? static_cast<double>(ok) / samples : 0;
  state.counters["full_frame_fraction"] =
      roi.frames ? static_cast<double>(roi.full_frames) / roi.frames : 0;
  state.counters["region_pixel_fraction"] = roi.region_pixel_fraction;
}
BENCHMARK(BM_CameraDeviceFrame)
    ->ArgName("roi")
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond);

void BM_FuseThreeCameras(benchmark::State& state) {
  std::vector<server::PoseEstimate> estimates(3);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n(0, 1);
  for (auto& e : estimates) {
    PoseTangent xi;
    for (int k = 0; k < 6; ++k) xi[k] = n(rng) * (k < 3 ? 1e-3 : 0.3);
    e.transform = Se3Exp(xi) * Pose(0, 0, 600, 20, 0);
    e.covariance = PoseCovariance::Identity() * 0.01;
    e.covariance.diagonal().head<3>().setConstant(1e-6);
  }
  for (auto _ : state) {
    auto fused = server::FusePoseEstimates(estimates);
    benchmark::DoNotOptimize(fused);
  }
}
BENCHMARK(BM_FuseThreeCameras)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
