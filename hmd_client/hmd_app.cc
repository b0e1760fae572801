#include "hmd_client/hmd_app.h"

#include "core/clock.h"
#include "core/logging.h"
#include "hmd_client/scene_meshes.h"
#include "hmd_client/snapshot.h"

#include <chrono>
#include <cstdio>
#include <thread>

namespace ostnav::hmd {
namespace {

std::string Milliseconds(double seconds) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.0f ms", seconds * 1000.0);
  return text;
}

}  // namespace

HmdApp::HmdApp(SceneConfig config, HmdAppOptions options)
    : config_(std::move(config)), options_(std::move(options)), feed_(config_) {
  eyes_ = EyesFromConfig(config_.eyes);
  GlWindowOptions window;
  window.visible = !options_.offscreen;
  window.fullscreen = config_.display.fullscreen;
  window.monitor = config_.display.monitor;
  window.vsync = config_.display.vsync && !options_.offscreen;
  window.width = options_.offscreen ? 64 : config_.display.window_width;
  window.height = options_.offscreen ? 64 : config_.display.window_height;
  window_ = std::make_unique<GlWindow>(window);
  OSTNAV_LOG_INFO("hmd: OpenGL " << window_->Describe());
  renderer_ = std::make_unique<StereoRenderer>(config_.eyes.width, config_.eyes.height);
  SceneMeshIds meshes = UploadSceneMeshes(config_, *renderer_);
  builder_ = std::make_unique<SceneFrameBuilder>(config_, std::move(meshes));
  PrepareRepository(config_, repository_);
  igtl::TransformClientOptions client;
  client.host = config_.server.host;
  client.port = config_.server.port;
  client_ = std::make_unique<igtl::TransformClient>(client);
}

HmdApp::~HmdApp() {
  if (client_) client_->Stop();
  renderer_.reset();  // GL objects go while the context exists
  window_.reset();
}

HmdRunSummary HmdApp::Run(const std::atomic<bool>& stop) {
  HmdRunSummary summary;
  double fps = 0;
  double previous_start_s = -1;
  double busy_s = 0;
  const std::string server = config_.server.host + ":" + std::to_string(config_.server.port);
  while (!stop.load()) {
    if (options_.frames && summary.frames >= *options_.frames) break;
    const double start_s = NowSeconds();
    if (previous_start_s >= 0 && start_s > previous_start_s) {
      const double instant_fps = 1.0 / (start_s - previous_start_s);
      fps = fps == 0 ? instant_fps : 0.9 * fps + 0.1 * instant_fps;
    }
    previous_start_s = start_s;
    feed_.Update(*client_, repository_);
    SceneFrame frame = builder_->Build(repository_, start_s);
    if (!client_->connected()) {
      frame.list.banner.insert(frame.list.banner.begin(),
                               "NO CONNECTION to ostnav-server at " + server);
    }
    std::string hud = "pose age ";
    const std::optional<double> age = feed_.OldestMeasurementAge(start_s);
    hud += age ? Milliseconds(*age) : std::string("--");
    char rate[48];
    std::snprintf(rate, sizeof(rate), " | %.0f fps | frame %d", fps, summary.frames + 1);
    hud += rate;
    frame.list.hud = hud;
    renderer_->Render(frame.list, eyes_);
    if (!options_.offscreen) {
      renderer_->PresentToWindow(window_->framebuffer_width(), window_->framebuffer_height());
      window_->SwapBuffers();
      if (window_->PollCloseRequested()) break;
    } else {
      StereoRenderer::Finish();
    }
    const double end_s = NowSeconds();
    busy_s += end_s - start_s;
    ++summary.frames;
    if (options_.offscreen && options_.offscreen_rate_hz > 0) {
      const double wait_s = 1.0 / options_.offscreen_rate_hz - (end_s - start_s);
      if (wait_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait_s));
    }
  }
  summary.connected_at_end = client_->connected();
  summary.mean_frame_cpu_ms = summary.frames > 0 ? 1000.0 * busy_s / summary.frames : 0;
  if (options_.snapshot && summary.frames > 0) {
    WriteSnapshot(renderer_->ReadSideBySide(), renderer_->eye_width(), *options_.snapshot);
    OSTNAV_LOG_INFO("hmd: snapshot written to " << options_.snapshot->string());
  }
  return summary;
}

}  // namespace ostnav::hmd
