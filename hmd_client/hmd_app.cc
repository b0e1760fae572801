#include "hmd_client/hmd_app.h"

#include "core/clock.h"
#include "core/logging.h"
#include "hmd_client/scene_meshes.h"
#include "hmd_client/snapshot.h"

#include <chrono>
#include <cstdio>
#include <thread>

namespace ostnav::hmd {

HmdApp::HmdApp(SceneConfig config, HmdAppOptions options)
    : config_(std::move(config)), options_(std::move(options)), feed_(config_) {
  eyes_ = EyesFromConfig(config_.eyes);
  DisplayConfig display = config_.display;
  display.vsync = display.vsync && !options_.offscreen;
  output_ = std::make_unique<DisplayOutput>(display, options_.offscreen);
  OSTNAV_LOG_INFO("hmd: OpenGL " << output_->main_window().Describe());
  renderer_ = std::make_unique<StereoRenderer>(config_.eyes.width, config_.eyes.height);
  SceneMeshIds meshes = UploadSceneMeshes(config_, *renderer_);
  pipeline_ = std::make_unique<FramePipeline>(config_, std::move(meshes));
  OSTNAV_LOG_INFO("hmd: prediction " << ToString(config_.prediction.method) << ", "
                                     << 1000.0 * config_.prediction.display_latency_s
                                     << " ms ahead");
  igtl::TransformClientOptions client;
  client.host = config_.server.host;
  client.port = config_.server.port;
  client_ = std::make_unique<igtl::TransformClient>(client);
}

HmdApp::~HmdApp() {
  if (client_) client_->Stop();
  pipeline_.reset();
  renderer_.reset();  // GL objects go while the context exists
  output_.reset();
}

HmdRunSummary HmdApp::Run(const std::atomic<bool>& stop) {
  HmdRunSummary summary;
  summary.prediction = ToString(config_.prediction.method);
  summary.display_latency_ms = 1000.0 * config_.prediction.display_latency_s;
  summary.display_mode = ToString(output_->mode());
  double fps = 0;
  double previous_start_s = -1;
  double busy_s = 0;
  const std::string server = config_.server.host + ":" + std::to_string(config_.server.port);
  std::optional<bool> was_connected;
  std::optional<Visibility> instrument_was;
  while (!stop.load()) {
    if (options_.frames && summary.frames >= *options_.frames) break;
    const double start_s = NowSeconds();
    if (previous_start_s >= 0 && start_s > previous_start_s) {
      const double instant_fps = 1.0 / (start_s - previous_start_s);
      fps = fps == 0 ? instant_fps : 0.9 * fps + 0.1 * instant_fps;
    }
    previous_start_s = start_s;
    for (const LiveTransformFeed::Sample& sample : feed_.Take(*client_)) {
      pipeline_->AddSample(sample.name, sample.measured);
    }
    FramePipelineFrame out = pipeline_->Build(start_s);
    SceneFrame& frame = out.scene;
    const bool connected = client_->connected();
    if (!connected) {
      frame.list.banner.insert(frame.list.banner.begin(),
                               "NO CONNECTION to ostnav-server at " + server);
      ++summary.frames_without_connection;
    }
    if (!was_connected || *was_connected != connected) {
      if (connected) {
        OSTNAV_LOG_INFO("hmd: connected to " << server << " (connection " << client_->connections()
                                             << ", frame " << summary.frames + 1 << ")");
      } else {
        OSTNAV_LOG_WARNING("hmd: NO CONNECTION to " << server << " (frame " << summary.frames + 1
                                                    << ")");
      }
      was_connected = connected;
    }
    if (config_.instrument && (!instrument_was || *instrument_was != frame.instrument)) {
      const char* how = frame.instrument == Visibility::kNormal    ? "drawn"
                        : frame.instrument == Visibility::kWarning ? "drawn in the warning style"
                                                                   : "hidden";
      OSTNAV_LOG_INFO("hmd: " << config_.instrument->name << " " << how << " (frame "
                              << summary.frames + 1 << ")");
      instrument_was = frame.instrument;
    }
    char rate[48];
    std::snprintf(rate, sizeof(rate), " | %.0f fps | frame %d", fps, summary.frames + 1);
    frame.list.hud += rate;
    renderer_->Render(frame.list, eyes_);
    if (!output_->offscreen()) {
      output_->Draw(*renderer_);
      output_->Swap();
      if (output_->PollCloseRequested()) break;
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
  summary.connections = client_->connections();
  summary.mean_frame_cpu_ms = summary.frames > 0 ? 1000.0 * busy_s / summary.frames : 0;
  summary.mean_pose_age_ms = 1000.0 * pipeline_->pose_age().mean_s;
  summary.max_pose_age_ms = 1000.0 * pipeline_->pose_age().max_s;
  if (options_.snapshot && summary.frames > 0) {
    WriteSnapshot(renderer_->ReadSideBySide(), renderer_->eye_width(), *options_.snapshot);
    OSTNAV_LOG_INFO("hmd: snapshot written to " << options_.snapshot->string());
  }
  return summary;
}

}  // namespace ostnav::hmd
