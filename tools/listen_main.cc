// ostnav-listen: connects to an OpenIGTLink server (ostnav-server, PlusServer) and prints, once
// per second, every transform it receives: name, status, rate and latest value.
//
//   ostnav-listen [--host H] [--port P] [--seconds S] [--v2]

#include "core/clock.h"
#include "core/logging.h"
#include "igtl/transform_client.h"
#include "tools/cli/options.h"

#include <Eigen/Geometry>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <thread>
#include <vector>

namespace {

using namespace ostnav;
namespace cli = ostnav::cli;

constexpr const char* kUsage = R"(usage: ostnav-listen [--host H] [--port P] [--seconds S] [--v2]

Connects to an OpenIGTLink server and prints, once per second, each transform received: its
name, status, rate (Hz) and latest value (translation in mm, rotation as the quaternion
w x y z). Reconnects if the server goes away.

)";
constexpr const char* kExitCodes =
    "\nExit codes: 0 connected at least once, 1 never connected, 2 wrong command line.\n";

cli::OptionSet DeclaredOptions() {
  cli::OptionSet options;
  options.Value("--host", "H", "server address (default 127.0.0.1)")
      .Value("--port", "P", "server port (default 18944)")
      .Value("--seconds", "S", "stop after S seconds (default: run until Ctrl-C)")
      .Flag("--v2",
            "send a header-version-2 message first, so the server sends version 2 with each\n"
            "transform's status (without it a PLUS-style server sends only valid transforms)");
  return options;
}

std::string Usage() {
  return DeclaredOptions().Usage(kUsage, kExitCodes);
}

// A pose older than this prints as MISSING: a stale pose is never shown as valid.
constexpr double kStaleAfterS = 1.0;

std::atomic<bool> g_stop{false};
void OnSignal(int) {
  g_stop = true;
}

struct Arguments {
  std::string host = "127.0.0.1";
  int port = 18944;
  double seconds = 0;  // 0: until stopped
  bool v2 = false;
};

// Parses the command line; exits with 2 (and the usage) on a mistake.
Arguments Parse(int argc, char** argv) {
  Arguments args;
  try {
    const cli::ParsedOptions parsed = DeclaredOptions().Parse(cli::Arguments(argc, argv));
    if (parsed.help()) {
      std::fputs(Usage().c_str(), stdout);
      std::exit(0);
    }
    args.host = parsed.Get("--host", args.host);
    args.port = static_cast<int>(parsed.Integer("--port", args.port, 1, 65535));
    args.seconds = parsed.Number("--seconds", args.seconds);
    if (parsed.Has("--seconds") && !(args.seconds > 0)) {
      throw cli::UsageError("--seconds must be positive");
    }
    args.v2 = parsed.Flag("--v2");
  } catch (const cli::UsageError& e) {
    std::fprintf(stderr, "ostnav-listen: %s\n%s", e.what(), Usage().c_str());
    std::exit(2);
  }
  return args;
}

void PrintReport(const igtl::TransformClient& client, double elapsed_s,
                 std::map<std::string, std::uint64_t>& last_counts, double interval_s) {
  const double now_s = NowSeconds();
  const std::vector<std::string> names = client.Names();
  std::printf("%7.1f s  %s  %zu transform%s\n", elapsed_s,
              client.connected() ? "connected" : "not connected", names.size(),
              names.size() == 1 ? "" : "s");
  for (const std::string& name : names) {
    const auto latest = client.Latest(name);
    if (!latest) continue;
    std::uint64_t& last = last_counts[name];
    const double rate_hz = static_cast<double>(latest->count - last) / interval_s;
    last = latest->count;
    const Eigen::Matrix4d& m = latest->transform.from_to_to;
    const Eigen::Quaterniond q(Eigen::Matrix3d(m.topLeftCorner<3, 3>()));
    std::printf("  %-28s %-24s %7.1f Hz  t=[%9.3f %9.3f %9.3f] mm  q=[%7.4f %7.4f %7.4f %7.4f]\n",
                name.c_str(), std::string(ToString(latest->StatusAt(now_s, kStaleAfterS))).c_str(),
                rate_hz, m(0, 3), m(1, 3), m(2, 3), q.w(), q.x(), q.y(), q.z());
  }
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const Arguments args = Parse(argc, argv);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::signal(SIGPIPE, SIG_IGN);
  SetLogLevel(LogLevel::kWarning);  // the report is the output; reconnect notices stay quiet

  igtl::TransformClient client(
      {.host = args.host, .port = args.port, .request_header_version_2 = args.v2});
  std::map<std::string, std::uint64_t> last_counts;
  const double start_s = NowSeconds();
  double last_report_s = start_s;
  while (!g_stop.load()) {
    const double now_s = NowSeconds();
    if (args.seconds > 0 && now_s - start_s >= args.seconds) break;
    if (now_s - last_report_s >= 1.0) {
      PrintReport(client, now_s - start_s, last_counts, now_s - last_report_s);
      last_report_s = now_s;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const bool ever_connected = client.connections() > 0;
  client.Stop();
  if (!ever_connected) {
    std::fprintf(stderr, "ostnav-listen: never connected to %s:%d\n", args.host.c_str(), args.port);
    return 1;
  }
  return 0;
}
