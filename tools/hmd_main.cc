// ostnav-hmd: the stereo HMD client. Draws the scene of a scene file (models, plan, instrument)
// for both eyes of an optical see-through HMD, placed by the live transforms from ostnav-server.
//
//   ostnav-hmd --config configs/demo-scene.json [--host H] [--port P]
//              [--offscreen] [--snapshot DIR] [--frames N] [--log-level L]
//
// --offscreen renders into a hidden window (under Xvfb when there is no display: started and
// stopped here), --snapshot writes DIR/left.png, right.png and side_by_side.png of the last
// frame, --frames stops after N frames. Exit 0 when done, 1 on an error, 2 on bad arguments.

#include "core/config_reader.h"
#include "core/logging.h"
#include "hmd_client/hmd_app.h"
#include "hmd_client/virtual_display.h"
#include "tools/cli/options.h"

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

namespace {

std::atomic<bool> stop_requested{false};

void RequestStop(int) {
  stop_requested = true;
}

constexpr const char* kUsage =
    "usage: ostnav-hmd --config SCENE.json [--host H] [--port P] [--offscreen]\n"
    "                  [--snapshot DIR] [--frames N] [--log-level debug|info|warning]\n";

ostnav::cli::OptionSet DeclaredOptions() {
  ostnav::cli::OptionSet options;
  options.Required("--config", "SCENE.json", "the scene")
      .Value("--host", "H", "the server (default: the scene's)")
      .Value("--port", "P", "the server's port (default: the scene's)")
      .Flag("--offscreen", "render into a hidden window (under Xvfb when there is no display)")
      .Value("--snapshot", "DIR",
             "write DIR/left.png, right.png, side_by_side.png of the last frame")
      .Value("--frames", "N", "stop after N frames")
      .Value("--log-level", "L", "debug, info or warning");
  return options;
}

int Usage(const std::string& problem) {
  std::cerr << "ostnav-hmd: " << problem << "\n" << kUsage;
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ostnav;
  namespace cli = ostnav::cli;
  std::string config_path;
  std::optional<std::string> host;
  std::optional<int> port;
  hmd::HmdAppOptions options;
  try {
    const cli::ParsedOptions parsed = DeclaredOptions().Parse(cli::Arguments(argc, argv));
    if (parsed.help()) {
      std::cout << kUsage << DeclaredOptions().Help();
      return 0;
    }
    config_path = parsed.Required("--config");
    host = parsed.Get("--host");
    if (const auto p = parsed.Integer("--port", 1, 65535)) port = static_cast<int>(*p);
    options.offscreen = parsed.Flag("--offscreen");
    if (const auto dir = parsed.Get("--snapshot")) options.snapshot = *dir;
    if (const auto n = parsed.Integer("--frames", 1, 100000000))
      options.frames = static_cast<int>(*n);
    if (const auto level = parsed.Get("--log-level")) {
      try {
        SetLogLevel(LogLevelFromString(*level));
      } catch (const std::invalid_argument&) {
        return Usage("unknown log level " + *level);
      }
    }
  } catch (const cli::UsageError& e) {
    return Usage(e.what());
  }
  std::signal(SIGINT, RequestStop);
  std::signal(SIGTERM, RequestStop);
  try {
    hmd::SceneConfig scene = hmd::LoadSceneConfig(config_path);
    if (host) scene.server.host = *host;
    if (port) scene.server.port = *port;
    // Headless machines (CI, make demo): the same GL path under a private Xvfb.
    std::unique_ptr<hmd::VirtualDisplay> display;
    if (options.offscreen) display = hmd::VirtualDisplay::StartIfNoDisplay();
    hmd::HmdRunSummary summary;
    {
      hmd::HmdApp app(std::move(scene), options);
      summary = app.Run(stop_requested);
    }
    std::printf("ostnav-hmd: %d frames, %s at the end, %.2f ms per frame (build + render)\n",
                summary.frames, summary.connected_at_end ? "connected" : "no connection",
                summary.mean_frame_cpu_ms);
    std::printf(
        "ostnav-hmd: pose age at display %.1f ms mean, %.1f ms max; prediction %s (+%.0f ms); "
        "display %s; %d frames without connection, %llu connection(s)\n",
        summary.mean_pose_age_ms, summary.max_pose_age_ms, summary.prediction.c_str(),
        summary.display_latency_ms, summary.display_mode.c_str(), summary.frames_without_connection,
        static_cast<unsigned long long>(summary.connections));
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "ostnav-hmd: " << e.what() << "\n";
    return 1;
  }
}
