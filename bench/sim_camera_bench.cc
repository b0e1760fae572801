// The simulated cameras' cost per frame: rendering tags (supersampled), blur, noise, and the
// IMAGE encoding ostnav-sim streams, at 1280x720 and 640x480, for the supersampling defaults
// (sim/camera_stream.h). The scene is the demo room's: a reference with four 40 mm tags at
// about 700 mm and a stylus with two 30 mm tags, each covering a few percent of the image.
#include "igtl/image_message.h"
#include "igtl/message.h"
#include "sim/camera/sensor_noise.h"
#include "sim/camera/tag_renderer.h"

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>

namespace ostnav::sim {
namespace {

SimCamera Camera(int width, int height) {
  SimCamera camera;
  camera.width = width;
  camera.height = height;
  camera.fx = camera.fy = width * 0.78;  // about 79 degrees horizontal field of view
  camera.cx = (width - 1) / 2.0;
  camera.cy = (height - 1) / 2.0;
  camera.distortion = {-0.05, 0.02, 0, 0, 0};
  return camera;
}

std::vector<SimTagBody> DemoBodies() {
  auto place = [](double x, double y) {
    Rigid3 t = Rigid3::Identity();
    t.translation() = Eigen::Vector3d(x, y, 0);
    return t;
  };
  SimTagBody reference;
  reference.name = "Reference";
  for (int i = 0; i < 4; ++i) {
    reference.tags.push_back({i, 40, place((i % 2) * 60 - 30, (i / 2) * 60 - 30)});
  }
  reference.body_to_camera = Rigid3(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()));
  reference.body_to_camera.translation() = Eigen::Vector3d(-60, 20, 700);
  SimTagBody stylus;
  stylus.name = "Stylus";
  stylus.tags.push_back({10, 30, place(0, 0)});
  stylus.tags.push_back({11, 30, place(45, 0)});
  stylus.body_to_camera = Rigid3(Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitX()));
  stylus.body_to_camera.translation() = Eigen::Vector3d(90, -30, 650);
  return {reference, stylus};
}

// Args: width, height, supersampling.
void BM_RenderFrame(benchmark::State& state) {
  TagRenderer renderer(Camera(static_cast<int>(state.range(0)), static_cast<int>(state.range(1))));
  const std::vector<SimTagBody> bodies = DemoBodies();
  RenderOptions options;
  options.supersampling = static_cast<int>(state.range(2));
  unsigned seed = 1;
  for (auto _ : state) {
    options.seed = seed++;
    RenderedFrame frame = renderer.Render(bodies, options);
    benchmark::DoNotOptimize(frame.image.pixels.data());
  }
  state.SetLabel(std::to_string(state.range(0)) + "x" + std::to_string(state.range(1)) + " ss" +
                 std::to_string(state.range(2)));
}
BENCHMARK(BM_RenderFrame)
    ->Args({1280, 720, 1})
    ->Args({1280, 720, 2})
    ->Args({1280, 720, 3})
    ->Args({1280, 720, 4})
    ->Args({640, 480, 1})
    ->Args({640, 480, 2})
    ->Args({640, 480, 4})
    ->Unit(benchmark::kMillisecond);

// What a CameraStream does per frame (sim/camera_stream.cc): render without the renderer's own
// noise, add the fast sensor noise, encode the IMAGE message. Args: width, height, supersampling.
void BM_StreamFrame(benchmark::State& state) {
  TagRenderer renderer(Camera(static_cast<int>(state.range(0)), static_cast<int>(state.range(1))));
  const std::vector<SimTagBody> bodies = DemoBodies();
  RenderOptions options;
  options.supersampling = static_cast<int>(state.range(2));
  options.noise_sigma_grey = 0;
  unsigned seed = 1;
  for (auto _ : state) {
    RenderedFrame frame = renderer.Render(bodies, options);
    AddSensorNoise(frame.image, 2.0, seed++);
    igtl::GreyImage image{frame.image.width, frame.image.height, std::move(frame.image.pixels)};
    std::vector<std::uint8_t> bytes = igtl::Encode(igtl::MakeImageMessage("CamA", image, 1));
    benchmark::DoNotOptimize(bytes.data());
  }
  state.SetLabel(std::to_string(state.range(0)) + "x" + std::to_string(state.range(1)) + " ss" +
                 std::to_string(state.range(2)));
}
BENCHMARK(BM_StreamFrame)
    ->Args({1280, 720, 1})
    ->Args({1280, 720, 2})
    ->Args({1280, 720, 4})
    ->Args({640, 480, 2})
    ->Args({640, 480, 4})
    ->Unit(benchmark::kMillisecond);

// The IMAGE message of a 1280x720 frame, as each camera sends it once to all its clients.
void BM_EncodeImage(benchmark::State& state) {
  igtl::GreyImage image;
  image.width = 1280;
  image.height = 720;
  image.pixels.assign(1280 * 720, 128);
  for (auto _ : state) {
    std::vector<std::uint8_t> bytes =
        igtl::Encode(igtl::MakeImageMessage("CamA", image, 123456789));
    benchmark::DoNotOptimize(bytes.data());
  }
}
BENCHMARK(BM_EncodeImage)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ostnav::sim

BENCHMARK_MAIN();
