// ostnav-sim: the virtual operating room. For now one device: a simulated NDI Polaris/Vega that
// speaks the Combined API over a pseudo-terminal or TCP.
//
//   ostnav-sim ndi [--pty | --tcp [HOST:PORT]] [--scenario FILE] [--truth FILE.igs.mha]
//                  [--seconds N]
//
// The first line of stdout is where to connect: the pty slave path (/dev/pts/N) or HOST:PORT.
// Ctrl-C (SIGINT/SIGTERM) or --seconds stops it cleanly, flushing the ground truth.
// Exit codes: 0 ok, 1 a file or port that cannot be used, 2 a wrong command line.
#include "core/config_reader.h"
#include "core/logging.h"
#include "sim/ndi_server.h"
#include "sim/scenario.h"

#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <string>
#include <thread>

namespace {

constexpr const char* kUsage = R"(usage:
  ostnav-sim ndi [--pty | --tcp [HOST:PORT]] [--scenario FILE] [--truth FILE.igs.mha]
                 [--seconds N]
      serves a simulated NDI tracker; --pty (the default) prints the slave path on the first
      line of stdout, --tcp listens on HOST:PORT (default 127.0.0.1:8765). Without --scenario
      the default scene: a Vicra, an 8700339 reference and an 8700340 stylus.
  ostnav-sim --help
exit codes: 0 ok, 1 bad scenario file or unusable port, 2 wrong command line
)";

std::atomic<bool> g_stop{false};

void OnSignal(int) {
  g_stop = true;
}

int UsageError(const std::string& problem) {
  std::cerr << "ostnav-sim: " << problem << "\n" << kUsage;
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ostnav;
  if (argc >= 2 && std::string(argv[1]) == "--help") {
    std::cout << kUsage;
    return 0;
  }
  if (argc < 2 || std::string(argv[1]) != "ndi") return UsageError("expected the device: ndi");
  sim::NdiServerOptions options;
  std::string scenario_file;
  double seconds = -1;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc && argv[i + 1][0] != '-';
    if (arg == "--pty") {
      options.transport = sim::NdiTransport::kPty;
    } else if (arg == "--tcp") {
      options.transport = sim::NdiTransport::kTcp;
      if (has_value) {
        const std::string address = argv[++i];
        const std::size_t colon = address.rfind(':');
        if (colon == std::string::npos) return UsageError("--tcp wants HOST:PORT, got " + address);
        options.host = address.substr(0, colon);
        try {
          options.port = std::stoi(address.substr(colon + 1));
        } catch (const std::exception&) {
          return UsageError("--tcp: not a port number in " + address);
        }
        if (options.port < 0 || options.port > 65535) return UsageError("--tcp: port out of range");
      }
    } else if (arg == "--scenario" && has_value) {
      scenario_file = argv[++i];
    } else if (arg == "--truth" && has_value) {
      options.truth_path = argv[++i];
    } else if (arg == "--seconds" && has_value) {
      try {
        seconds = std::stod(argv[++i]);
      } catch (const std::exception&) {
        return UsageError("--seconds wants a number");
      }
    } else {
      return UsageError("unknown or incomplete option " + arg);
    }
  }
  try {
    const sim::Scenario scenario =
        scenario_file.empty() ? sim::DefaultScenario() : sim::LoadScenario(scenario_file);
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    sim::NdiServer server(scenario, options);
    std::cout << server.address() << std::endl;  // the first line: where to connect
    while (!g_stop && (seconds < 0 || server.ScenarioTime() < seconds)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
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
