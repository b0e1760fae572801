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

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <string>

namespace {

std::atomic<bool> stop_requested{false};

void RequestStop(int) {
  stop_requested = true;
}

int Usage(const std::string& problem) {
  std::cerr << "ostnav-hmd: " << problem << "\n"
            << "usage: ostnav-hmd --config SCENE.json [--host H] [--port P] [--offscreen]\n"
            << "                  [--snapshot DIR] [--frames N] [--log-level debug|info|warning]\n";
  return 2;
}

bool ParseInt(const std::string& text, int low, int high, int* value) {
  try {
    std::size_t used = 0;
    const long parsed = std::stol(text, &used);
    if (used != text.size() || parsed < low || parsed > high) return false;
    *value = static_cast<int>(parsed);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ostnav;
  std::string config_path;
  std::optional<std::string> host;
  std::optional<int> port;
  hmd::HmdAppOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&](const char* name) -> std::optional<std::string> {
      if (i + 1 >= argc) return std::nullopt;
      (void)name;
      return std::string(argv[++i]);
    };
    if (arg == "--offscreen") {
      options.offscreen = true;
    } else if (arg == "--config" || arg == "--host" || arg == "--port" || arg == "--snapshot" ||
               arg == "--frames" || arg == "--log-level") {
      const std::optional<std::string> v = value(arg.c_str());
      if (!v) return Usage(arg + " needs a value");
      if (arg == "--config") config_path = *v;
      if (arg == "--host") host = *v;
      if (arg == "--snapshot") options.snapshot = *v;
      if (arg == "--port") {
        int p = 0;
        if (!ParseInt(*v, 1, 65535, &p)) return Usage("--port must be 1 to 65535, not " + *v);
        port = p;
      }
      if (arg == "--frames") {
        int n = 0;
        if (!ParseInt(*v, 1, 100000000, &n))
          return Usage("--frames must be a positive count, not " + *v);
        options.frames = n;
      }
      if (arg == "--log-level") {
        try {
          SetLogLevel(LogLevelFromString(*v));
        } catch (const std::invalid_argument&) {
          return Usage("unknown log level " + *v);
        }
      }
    } else if (arg == "--help" || arg == "-h") {
      Usage("help");
      return 0;
    } else {
      return Usage("unknown argument " + arg);
    }
  }
  if (config_path.empty()) return Usage("--config is required");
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
