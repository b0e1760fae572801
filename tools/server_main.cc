// ostnav-server: the tracking server. Reads a device-set config, starts its devices (and the
// virtual operating room where the config says "simulate"), publishes every configured transform
// per device frame and streams them over OpenIGTLink.
//
//   ostnav-server --config FILE [--port P] [--duration S]
//
// Prints the bound address and the published transforms at start, then a health line every 5 s.
// SIGINT or SIGTERM (or --duration) stops it cleanly: devices stopped, clients disconnected.
// Exit codes: 0 ok, 1 a bad config or a device/port that cannot be used, 2 a wrong command line.
#include "core/clock.h"
#include "core/config_reader.h"
#include "core/device_set_config.h"
#include "core/logging.h"
#include "server/calibration_store.h"
#include "server/commands/command_handler.h"
#include "server/network/igtl_server.h"
#include "server/recording/recorder.h"
#include "server/tracking_server.h"
#include "tools/cli/options.h"

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace cli = ostnav::cli;

constexpr const char* kUsage = R"(usage:
  ostnav-server --config FILE [--port P] [--duration S]
      runs the tracking server of a device-set config (configs/README.md): its devices, the
      transforms it publishes and OpenIGTLink streaming on the config's address and port
)";
constexpr const char* kHelpAndExitCodes = R"(  ostnav-server --help
exit codes: 0 ok, 1 bad config or unusable device or port, 2 wrong command line
)";

ostnav::cli::OptionSet DeclaredOptions() {
  ostnav::cli::OptionSet options;
  options.Required("--config", "FILE", "the device-set config")
      .Value("--port", "P", "listen on P instead of the config's server.port (0: any free port)")
      .Value("--duration", "S", "stop after S seconds (default 0: until SIGINT or SIGTERM)");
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
  std::cerr << "ostnav-server: " << problem << "\n" << Usage();
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ostnav;
  std::string config_path;
  std::optional<int> port;
  double duration_s = 0;
  try {
    const cli::ParsedOptions parsed = DeclaredOptions().Parse(cli::Arguments(argc, argv));
    if (parsed.help()) {
      std::cout << Usage();
      return 0;
    }
    config_path = parsed.Required("--config");
    if (const auto p = parsed.Integer("--port", 0, 65535)) port = static_cast<int>(*p);
    duration_s = parsed.Number("--duration", 0);
    if (!(duration_s >= 0)) return UsageError("--duration must not be negative");
  } catch (const cli::UsageError& e) {
    return UsageError(e.what());
  }

  try {
    DeviceSetConfig config = LoadDeviceSetConfig(config_path);
    if (config.log) {
      SetLogLevel(config.log->level);
      if (config.log->file) LogToFile(config.log->file->string());
    }
    if (port) config.server.port = *port;

    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    std::signal(SIGPIPE, SIG_IGN);  // a client gone mid-write is an error return, not a death

    server::TrackingServer tracking(config);

    // Recording (by config or command) and the control commands. New calibrations and
    // recordings go beside the config unless it says otherwise.
    const std::filesystem::path config_folder = config.file.parent_path();
    const RecordingConfig recording =
        config.recording.value_or(RecordingConfig{config_folder / "recordings", {}, false});
    server::Recorder recorder(tracking.bus(), recording, config.publish);
    server::CalibrationStore store(tracking.repository(), config.calibrations,
                                   config_folder / "calibrations");
    server::CommandHandlerOptions command_options;
    command_options.control_secret = config.server.control_secret;
    command_options.status = [&tracking] { return tracking.Health(); };
    command_options.captures_folder = recording.folder / "captures";
    // The camera capture (StartCapture Kind="camera") takes frames from the camera devices and
    // saves into the intrinsics file each one's config names.
    command_options.cameras = [&tracking] {
      std::vector<server::CameraForCapture> cameras;
      for (const auto& device : tracking.devices()) {
        auto* camera = dynamic_cast<server::CameraDevice*>(device.get());
        const DeviceConfig* entry = tracking.config().FindDevice(device->name());
        if (camera && entry && entry->camera) {
          cameras.push_back({device->name(), camera, entry->camera->intrinsics});
        }
      }
      return cameras;
    };
    server::CommandHandler commands(tracking.bus(), tracking.repository(), &recorder, store,
                                    command_options);

    server::IgtlServerOptions igtl_options;
    igtl_options.config = config.server;
    server::IgtlServerHandlers handlers;
    handlers.status = [&tracking] {
      igtl::Status status;
      status.code = igtl::StatusCode::kOk;
      status.text = tracking.HealthJson();
      return status;
    };
    handlers.command = commands.AsCallback();
    server::IgtlServer igtl_server(igtl_options, handlers);
    igtl_server.Start();
    server::FrameBus::Subscription streaming = tracking.bus().Subscribe(
        [&igtl_server](const server::PublishedFrame& frame) { igtl_server.Publish(frame); });
    std::cout << "ostnav-server: OpenIGTLink on " << config.server.bind_address << ":"
              << igtl_server.port() << std::endl;
    std::cout << "ostnav-server: publishing";
    for (const std::string& name : tracking.published_names()) std::cout << " " << name;
    std::cout << std::endl;

    tracking.Start();
    if (recording.start) {
      std::cout << "ostnav-server: recording to " << recorder.Start().string() << std::endl;
    }
    const double start_s = NowSeconds();
    double next_health_s = start_s + 5.0;
    while (!g_stop && (duration_s <= 0 || NowSeconds() - start_s < duration_s)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (NowSeconds() >= next_health_s) {
        next_health_s += 5.0;
        std::string line = tracking.Health();
        const server::PublishedFrame last = tracking.bus().Last();
        line += "\n  now:";
        for (const server::PublishedTransform& transform : last.transforms) {
          line += " ";
          line += transform.name;
          line += "=";
          line += ToString(transform.pose.status);
        }
        line += "\n  clients: " + std::to_string(igtl_server.connected_clients()) + " connected";
        std::cout << line << std::endl;
      }
    }
    std::cout << "ostnav-server: stopping" << std::endl;
    // Devices first, so clients receive the last frames (every transform MISSING) before they
    // are disconnected.
    tracking.Stop();
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    streaming.Reset();
    igtl_server.Stop();
    recorder.Stop();
    std::cout << tracking.Health() << std::endl;
  } catch (const ConfigError& e) {
    std::cerr << "ostnav-server: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "ostnav-server: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
