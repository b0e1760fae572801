// ostnav-demo-status: the live status line of `make demo` (tools/demo.sh). Connects to
// ostnav-server over OpenIGTLink and, once a second, prints one line: every transform with its
// status and rate, and the latency from the measurement (the TRANSFORM's timestamp) to its
// arrival here (mean and max over the second). On a terminal the line is rewritten in place.
//
//   ostnav-demo-status [--host H] [--port P] [--seconds S] [--label TEXT]
//
// Exit codes: 0 connected at least once, 1 never connected, 2 wrong command line.

#include "core/clock.h"
#include "core/logging.h"
#include "igtl/transform_client.h"
#include "tools/cli/options.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <map>
#include <string>
#include <thread>
#include <vector>

namespace {

using namespace ostnav;
namespace cli = ostnav::cli;

std::atomic<bool> g_stop{false};
void OnSignal(int) {
  g_stop = true;
}

constexpr double kStaleAfterS = 0.5;

struct Arguments {
  std::string host = "127.0.0.1";
  int port = 18944;
  double seconds = 0;  // 0: until a signal
  std::string label;
};

constexpr const char* kUsage =
    "usage: ostnav-demo-status [--host H] [--port P] [--seconds S] [--label TEXT]\n";

cli::OptionSet DeclaredOptions() {
  cli::OptionSet options;
  options.Value("--host", "H", "server address (default 127.0.0.1)")
      .Value("--port", "P", "server port (default 18944)")
      .Value("--seconds", "S", "stop after S seconds (default 0: at SIGINT or SIGTERM)")
      .Value("--label", "TEXT", "printed at the start of the line");
  return options;
}

// Exits 0 after --help, 2 (with the usage) on a mistake.
Arguments Parse(int argc, char** argv) {
  Arguments a;
  try {
    const cli::ParsedOptions parsed = DeclaredOptions().Parse(cli::Arguments(argc, argv));
    if (parsed.help()) {
      std::printf("%s%s", kUsage, DeclaredOptions().Help().c_str());
      std::exit(0);
    }
    a.host = parsed.Get("--host", a.host);
    a.port = static_cast<int>(parsed.Integer("--port", a.port, 1, 65535));
    a.seconds = parsed.Number("--seconds", a.seconds);
    if (a.seconds < 0) throw cli::UsageError("--seconds must not be negative");
    a.label = parsed.Get("--label", a.label);
  } catch (const cli::UsageError& e) {
    std::fprintf(stderr, "ostnav-demo-status: %s\n%s", e.what(), kUsage);
    std::exit(2);
  }
  return a;
}

// Latency samples of the current second, over every name.
struct Latency {
  double sum_ms = 0, max_ms = 0;
  int count = 0;
  void Add(double ms) {
    sum_ms += ms;
    max_ms = std::max(max_ms, ms);
    ++count;
  }
};

}  // namespace

int main(int argc, char** argv) {
  const Arguments args = Parse(argc, argv);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::signal(SIGPIPE, SIG_IGN);
  SetLogLevel(LogLevel::kWarning);
  const bool terminal = ::isatty(STDOUT_FILENO) == 1;

  igtl::TransformClient client(
      {.host = args.host, .port = args.port, .request_header_version_2 = true});
  std::map<std::string, std::uint64_t> seen_counts, reported_counts;
  Latency latency;
  const double start_s = NowSeconds();
  double last_report_s = start_s;
  while (!g_stop.load()) {
    const double now_s = NowSeconds();
    if (args.seconds > 0 && now_s - start_s >= args.seconds) break;
    // Every new transform since the last look: its measurement-to-arrival time.
    for (const std::string& name : client.Names()) {
      const auto latest = client.Latest(name);
      if (!latest || latest->count == seen_counts[name]) continue;
      seen_counts[name] = latest->count;
      const double arrived_unix_s = UnixSecondsFromProcessSeconds(latest->received_s);
      const double measured_unix_s = FromIgtlTimestamp(latest->transform.timestamp);
      if (latest->transform.timestamp != 0) latency.Add(1000 * (arrived_unix_s - measured_unix_s));
    }
    if (now_s - last_report_s >= 1.0) {
      std::string line = "[";
      line += std::to_string(static_cast<int>(now_s - start_s + 0.5));
      line += " s] ";
      if (!args.label.empty()) {
        line += args.label;
        line += " | ";
      }
      if (!client.connected()) line += "not connected | ";
      for (const std::string& name : client.Names()) {
        const auto latest = client.Latest(name);
        if (!latest) continue;
        std::uint64_t& last = reported_counts[name];
        const double rate_hz = (latest->count - last) / (now_s - last_report_s);
        last = latest->count;
        char text[160];
        std::snprintf(text, sizeof text, "%s %s %.0f Hz, ", name.c_str(),
                      std::string(ToString(latest->StatusAt(now_s, kStaleAfterS))).c_str(),
                      rate_hz);
        line += text;
      }
      char text[96];
      if (latency.count > 0) {
        std::snprintf(text, sizeof text, "latency %.1f ms mean, %.1f ms max",
                      latency.sum_ms / latency.count, latency.max_ms);
      } else {
        std::snprintf(text, sizeof text, "latency -");
      }
      line += text;
      if (terminal) {
        std::printf("\r\033[K%s", line.c_str());
      } else {
        std::printf("%s\n", line.c_str());
      }
      std::fflush(stdout);
      latency = {};
      last_report_s = now_s;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (terminal) std::printf("\n");
  const bool ever_connected = client.connections() > 0;
  client.Stop();
  if (!ever_connected) {
    std::fprintf(stderr, "ostnav-demo-status: never connected to %s:%d\n", args.host.c_str(),
                 args.port);
    return 1;
  }
  return 0;
}
