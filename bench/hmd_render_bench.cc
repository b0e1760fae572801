// HMD client rendering cost on Mesa (llvmpipe), offscreen: one stereo frame of a 500k-triangle
// scene (predict the poses to the display time, build the DrawList, render both eyes, wait for
// the GPU: HmdApp's frame path, hmd_client/frame_pipeline.h), and the latency from a pose
// entering the client to the frame that uses it being drawn.
//
// Needs an X display; starts Xvfb itself when DISPLAY is unset. CPU time is the whole process's
// (llvmpipe rasterises on its own threads).

#include "core/transform_repository.h"
#include "hmd_client/frame_pipeline.h"
#include "hmd_client/gl_window.h"
#include "hmd_client/scene_frame.h"
#include "hmd_client/scene_meshes.h"
#include "hmd_client/shapes.h"
#include "hmd_client/stereo_renderer.h"
#include "hmd_client/virtual_display.h"

#include <benchmark/benchmark.h>

#include <memory>

namespace ostnav::hmd {
namespace {

constexpr const char* kScene = R"({
  "eyes": { "width": 1280, "height": 1024,
            "intrinsics": { "fx": 1400, "fy": 1400, "cx": 639.5, "cy": 511.5 }, "ipd_mm": 64 },
  "transforms": {
    "live": [ { "name": "HMDToTracker", "max_age_s": 1.0 },
              { "name": "ReferenceToTracker", "max_age_s": 1.0 },
              { "name": "StylusTipToReference", "max_age_s": 1.0 } ],
    "static": [ { "name": "ImageToReference",
                  "matrix": [1, 0, 0, 0,  0, 1, 0, 0,  0, 0, 1, 0,  0, 0, 0, 1] } ]
  },
  "models": [ { "name": "anatomy", "shape": { "type": "sphere", "center": [0, 0, 0], "radius_mm": 80 },
                "colour": [0.9, 0.9, 0.5], "opacity": 0.6 } ],
  "plan": { "entry": [40, 40, 90], "target": [0, 0, 0] },
  "instrument": { "tip_frame": "StylusTip" }
})";

struct Bench {
  std::unique_ptr<VirtualDisplay> display = VirtualDisplay::StartIfNoDisplay();
  std::unique_ptr<GlWindow> window;
  std::unique_ptr<StereoRenderer> renderer;
  SceneConfig config = ParseSceneConfig(kScene, "/tmp/bench-scene.json");
  std::unique_ptr<FramePipeline> pipeline;
  EyePair eyes;
  long long triangles = 0;
  double t = 0;

  Bench() {
    GlWindowOptions options;
    options.visible = false;
    options.vsync = false;
    window = std::make_unique<GlWindow>(options);
    renderer = std::make_unique<StereoRenderer>(config.eyes.width, config.eyes.height);
    eyes = EyesFromConfig(config.eyes);
    SceneMeshIds ids = UploadSceneMeshes(config, *renderer);
    // Replace the model by a sphere of about 500k triangles (710 x 355 segments).
    const registration::TriangleMesh heavy = SphereMesh(Eigen::Vector3d::Zero(), 80, 710);
    triangles = static_cast<long long>(heavy.triangles.size());
    ids.models[0] = renderer->AddMesh(GpuMesh::Triangles(heavy));
    pipeline = std::make_unique<FramePipeline>(config, ids);
    // The first frame compiles llvmpipe's shaders (seconds): not part of any frame's cost.
    Feed();
    Frame();
  }

  void Feed() {
    t += 0.01;
    TimedPose pose;
    pose.status = PoseStatus::kOk;
    pose.timestamp_s = t;
    pose.transform = FromRotationVector(Eigen::Vector3d(3.14159265358979, 0.01 * std::sin(t), 0),
                                        Eigen::Vector3d(0, 0, 450));
    pipeline->AddSample("HMDToTracker", pose);
    pose.transform = Rigid3::Identity();
    pipeline->AddSample("ReferenceToTracker", pose);
    pose.transform = Rigid3(Eigen::Translation3d(30, 30, 100));
    pipeline->AddSample("StylusTipToReference", pose);
  }

  void Frame() {
    const FramePipelineFrame frame = pipeline->Build(t);
    renderer->Render(frame.scene.list, eyes);
    StereoRenderer::Finish();
  }
};

Bench& Shared() {
  static Bench bench;
  return bench;
}

void BM_StereoFrame500kTriangles(benchmark::State& state) {
  Bench& bench = Shared();
  bench.Feed();
  for (auto _ : state) bench.Frame();
  state.counters["triangles"] = static_cast<double>(bench.triangles);
  state.counters["eye_pixels"] = bench.config.eyes.width * bench.config.eyes.height;
}
BENCHMARK(BM_StereoFrame500kTriangles)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime()
    ->MinTime(3.0);

// A pose enters the client (the predictor), and the frame built from it is drawn (glFinish): the
// client's share of "pose received -> frame drawn" (the display's scan-out comes on top).
void BM_PoseToFrameDrawn(benchmark::State& state) {
  Bench& bench = Shared();
  for (auto _ : state) {
    bench.Feed();
    bench.Frame();
  }
}
BENCHMARK(BM_PoseToFrameDrawn)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);

}  // namespace
}  // namespace ostnav::hmd

BENCHMARK_MAIN();
