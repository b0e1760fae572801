// ostnav-sim: the virtual operating room: a simulated NDI Polaris/Vega that speaks the Combined
// API over a pseudo-terminal or TCP and, when the scenario has cameras, each camera streaming
// OpenIGTLink IMAGE messages on 127.0.0.1:<igtl_port>, on the same scenario clock.
//
//   ostnav-sim ndi [--pty | --tcp [HOST:PORT]] [--scenario FILE] [--truth FILE.igs.mha]
//                  [--camera-truth PREFIX] [--camera-supersampling N] [--no-cameras]
//                  [--seconds N]
//
// The first line of stdout is where to connect: the pty slave path (/dev/pts/N) or HOST:PORT.
// Ctrl-C (SIGINT/SIGTERM) or --seconds stops it cleanly, flushing the ground truth.
// Exit codes: 0 ok, 1 a file or port that cannot be used, 2 a wrong command line.
#include "core/config_reader.h"
#include "core/logging.h"
#include "sim/camera_stream.h"
#include "sim/ndi_server.h"
#include "sim/scenario.h"
#include "tools/cli/options.h"

#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace cli = ostnav::cli;

constexpr const char* kUsage = R"(usage:
  ostnav-sim ndi [--pty | --tcp [HOST:PORT]] [--scenario FILE] [--truth FILE.igs.mha]
                 [--camera-truth PREFIX] [--camera-supersampling N] [--no-cameras]
                 [--seconds N]
      serves a simulated NDI tracker; --pty (the default) prints the slave path on the first
      line of stdout, --tcp listens on HOST:PORT (default 127.0.0.1:8765). Without --scenario
      the default scene: a Vicra, an 8700339 reference and an 8700340 stylus.
      A scenario with "cameras" also streams each camera as OpenIGTLink IMAGE messages (8-bit
      grey, device name = camera, timestamp = exposure) on 127.0.0.1:<igtl_port>.
)";
constexpr const char* kHelpAndExitCodes = R"(  ostnav-sim --help
exit codes: 0 ok, 1 bad scenario file or unusable port, 2 wrong command line
)";

ostnav::cli::OptionSet DeclaredOptions() {
  ostnav::cli::OptionSet options;
  options.Positionals("ndi", 1, 1)
      .Flag("--pty", "serve on a pseudo-terminal (the default)")
      .OptionalValue("--tcp", "HOST:PORT", "serve on TCP (default 127.0.0.1:8765)")
      .Value("--scenario", "FILE", "the scenario (default: a Vicra, a reference and a stylus)")
      .Value("--truth", "FILE", "the NDI ground truth (ToolToTracker per measurement)")
      .Value("--camera-truth", "PREFIX",
             "the camera ground truth, one file per camera:\n"
             "PREFIX<Camera>.igs.mha (<Tool>To<Camera> per frame, <Camera>ToTracker);\n"
             "default with --truth X.igs.mha: X-<Camera>.igs.mha")
      .Value("--camera-supersampling", "N", "samples per pixel per axis (default 2)")
      .Flag("--no-cameras", "serve the NDI tracker only")
      .Value("--seconds", "N", "stop after N scenario seconds (default: at SIGINT or SIGTERM)");
  return options;
}

// The synopsis, every option with its help, and the exit codes.
std::string Usage() {
  return DeclaredOptions().Usage(kUsage, kHelpAndExitCodes);
}

std::atomic<bool> g_stop{false};

void OnSignal(int) {
  g_stop = true;
}

int UsageError(const std::string& problem) {
  std::cerr << "ostnav-sim: " << problem << "\n" << Usage();
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ostnav;
  sim::NdiServerOptions options;
  std::string scenario_file;
  double seconds = -1;
  std::string camera_truth_prefix;
  int supersampling = sim::kDefaultCameraSupersampling;
  bool cameras = true;
  try {
    const cli::ParsedOptions parsed = DeclaredOptions().Parse(cli::Arguments(argc, argv));
    if (parsed.help()) {
      std::cout << Usage();
      return 0;
    }
    if (parsed.positionals().front() != "ndi") return UsageError("expected the device: ndi");
    if (parsed.Has("--pty") && parsed.Has("--tcp"))
      return UsageError("give --pty or --tcp, not both");
    if (const auto address = parsed.Get("--tcp")) {
      options.transport = sim::NdiTransport::kTcp;
      if (!address->empty()) {
        const std::size_t colon = address->rfind(':');
        if (colon == std::string::npos) return UsageError("--tcp wants HOST:PORT, got " + *address);
        options.host = address->substr(0, colon);
        options.port =
            static_cast<int>(cli::ParseInteger("--tcp", address->substr(colon + 1), 0, 65535));
      }
    }
    scenario_file = parsed.Get("--scenario", "");
    if (const auto truth = parsed.Get("--truth")) options.truth_path = *truth;
    camera_truth_prefix = parsed.Get("--camera-truth", "");
    supersampling =
        static_cast<int>(parsed.Integer("--camera-supersampling", supersampling, 1, 16));
    cameras = !parsed.Flag("--no-cameras");
    seconds = parsed.Number("--seconds", seconds);
  } catch (const cli::UsageError& e) {
    return UsageError(e.what());
  }
  try {
    const sim::Scenario scenario =
        scenario_file.empty() ? sim::DefaultScenario() : sim::LoadScenario(scenario_file);
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    sim::NdiServer server(scenario, options);
    // The cameras expose on the NDI server's scenario clock.
    std::vector<std::unique_ptr<sim::CameraStream>> streams;
    if (cameras && !scenario.cameras.empty()) {
      if (camera_truth_prefix.empty() && options.truth_path) {
        std::string truth = options.truth_path->string();
        const std::string suffix = ".igs.mha";
        if (truth.size() > suffix.size() &&
            truth.compare(truth.size() - suffix.size(), suffix.size(), suffix) == 0) {
          truth.resize(truth.size() - suffix.size());
        }
        camera_truth_prefix = truth + "-";
      }
      const auto shared = std::make_shared<const sim::Scenario>(scenario);
      for (std::size_t c = 0; c < scenario.cameras.size(); ++c) {
        sim::CameraStreamOptions camera_options;
        camera_options.supersampling = supersampling;
        if (!camera_truth_prefix.empty()) {
          std::string path = camera_truth_prefix;
          path += scenario.cameras[c].name;
          path += ".igs.mha";
          camera_options.truth_path = path;
        }
        streams.push_back(
            std::make_unique<sim::CameraStream>(shared, c, server.StartSeconds(), camera_options));
      }
    }
    std::cout << server.address() << std::endl;  // the first line: where to connect
    while (!g_stop && (seconds < 0 || server.ScenarioTime() < seconds)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    for (auto& stream : streams) {
      stream->Stop();
      OSTNAV_LOG_INFO("ostnav-sim camera "
                      << stream->name() << ": " << stream->frames_rendered() << " frames ("
                      << stream->frames_skipped() << " skipped), " << stream->mean_render_ms()
                      << " ms per frame (" << stream->mean_render_cpu_ms() << " ms CPU), "
                      << stream->clients_accepted() << " clients");
    }
    server.Stop();
    OSTNAV_LOG_INFO("ostnav-sim ndi: stopped after " << server.ScenarioTime() << " s, "
                                                     << server.commands_handled() << " commands");
  } catch (const std::exception& e) {
    std::cerr << "ostnav-sim: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
