// ostnav-ndi: talk to an NDI Polaris/Vega (or the virtual one) directly, without the server:
// bring it up with the tools of a device-set config and print what it tracks, or list the
// USB-serial adapters a tracker could be on. For setting up and checking real hardware.
#include "core/clock.h"
#include "core/device_set_config.h"
#include "core/logging.h"
#include "server/devices/ndi/ndi_tracker.h"
#include "server/devices/ndi/usb_discovery.h"
#include "tools/cli/options.h"

#include <csignal>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace {

using namespace ostnav;
namespace cli = ostnav::cli;

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) {
  g_stop = 1;
}

int Usage(int code) {
  std::fprintf(
      code == 0 ? stdout : stderr,
      "usage:\n"
      "  ostnav-ndi track --config FILE [--device NAME] [--seconds N]\n"
      "      bring up the NDI device of a device-set config with its tools and print,\n"
      "      once a second, each tool's status, position (mm) and marker fit error\n"
      "  ostnav-ndi list-usb [--config FILE]\n"
      "      list USB-serial adapters with the config's (or the default) ids and their tty\n"
      "exit codes: 0 ok, 1 error (bad config, device never came up), 2 bad command line\n");
  return code;
}

int ListUsb(const std::string& config_path) {
  std::vector<UsbId> ids = NdiSerialConfig{}.usb_ids;
  if (!config_path.empty()) {
    const DeviceSetConfig set = LoadDeviceSetConfig(config_path);
    for (const DeviceConfig& device : set.devices) {
      if (device.ndi && device.ndi->serial) ids = device.ndi->serial->usb_ids;
    }
  }
  std::string problem;
  const auto found = server::FindUsbSerialDevices(ids, &problem);
  std::string wanted;
  for (const UsbId& id : ids) {
    if (!wanted.empty()) wanted += ", ";
    wanted += ToString(id);
  }
  std::printf("looked for %s\n", wanted.c_str());
  if (!problem.empty()) std::printf("%s\n", problem.c_str());
  for (const auto& device : found) std::printf("found %s\n", device.description.c_str());
  if (found.empty()) std::printf("nothing found\n");
  return 0;
}

int Track(const std::string& config_path, std::string device_name, double seconds) {
  const DeviceSetConfig set = LoadDeviceSetConfig(config_path);
  const DeviceConfig* device = nullptr;
  for (const DeviceConfig& candidate : set.devices) {
    if (candidate.ndi && (device_name.empty() || candidate.name == device_name)) {
      device = &candidate;
      break;
    }
  }
  if (device == nullptr) {
    std::fprintf(stderr, "ostnav-ndi: %s has no NDI device%s\n", config_path.c_str(),
                 device_name.empty() ? "" : (" named " + device_name).c_str());
    return 1;
  }
  std::mutex mutex;
  std::map<std::string, server::NdiToolMeasurement> latest;
  std::map<std::string, int> frames;
  server::NdiTracker tracker(*device->ndi, server::NdiTracker::ToolsFromConfig(set, device->name),
                             [&](const std::vector<server::NdiToolMeasurement>& frame) {
                               std::lock_guard lock(mutex);
                               for (const auto& m : frame) {
                                 latest[m.tool_name] = m;
                                 ++frames[m.tool_name];
                               }
                             });
  tracker.Start();
  const double start = NowSeconds();
  bool ever_tracked = false;
  while (!g_stop && NowSeconds() - start < seconds) {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    ever_tracked = ever_tracked || tracker.tracking();
    std::lock_guard lock(mutex);
    std::printf("t=%5.1f s %s", NowSeconds() - start, tracker.tracking() ? "tracking" : "down");
    for (auto& [name, m] : latest) {
      const Eigen::Vector3d p = m.tool_to_tracker.transform.translation();
      std::printf(" | %s %s %d Hz", name.c_str(),
                  std::string(ToString(m.tool_to_tracker.status)).c_str(), frames[name]);
      if (m.tool_to_tracker.ok()) {
        std::printf(" (%.2f %.2f %.2f) mm rms %.3f", p.x(), p.y(), p.z(), m.rms_error_mm);
      }
      frames[name] = 0;
    }
    const auto& c = tracker.counters();
    std::printf(" | bad CRC %llu, truncated %llu, dropped %llu, reconnects %llu\n",
                static_cast<unsigned long long>(c.link.bad_crc.load()),
                static_cast<unsigned long long>(c.link.truncated.load()),
                static_cast<unsigned long long>(c.dropped_frames.load()),
                static_cast<unsigned long long>(c.reconnects.load()));
    std::fflush(stdout);
  }
  tracker.Stop();
  if (!ever_tracked) {
    std::fprintf(stderr, "ostnav-ndi: the device never came up (see the log above)\n");
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGPIPE, SIG_IGN);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  if (argc < 2) return Usage(2);
  const std::string command = argv[1];
  if (command == "--help" || command == "-h") return Usage(0);
  std::string config, device;
  double seconds = 1e9;
  try {
    cli::OptionSet options;
    options.Value("--config", "FILE", "the device-set config")
        .Value("--device", "NAME", "its NDI device (default: the first)")
        .Value("--seconds", "N", "stop after N seconds");
    const cli::ParsedOptions parsed =
        options.Parse(std::vector<std::string>(argv + 2, argv + argc));
    if (parsed.help()) return Usage(0);
    config = parsed.Get("--config", "");
    device = parsed.Get("--device", "");
    seconds = parsed.Number("--seconds", seconds);
    if (command == "track" && config.empty()) throw cli::UsageError("track needs --config FILE");
    if (command != "track" && command != "list-usb") {
      throw cli::UsageError("unknown command '" + command + "'");
    }
  } catch (const cli::UsageError& e) {
    std::fprintf(stderr, "ostnav-ndi: %s\n", e.what());
    return Usage(2);
  }
  try {
    if (command == "list-usb") return ListUsb(config);
    return Track(config, device, seconds);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ostnav-ndi: %s\n", e.what());
    return 1;
  }
}
