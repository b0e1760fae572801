// ostnav-listen: connects to an OpenIGTLink server (ostnav-server, PlusServer) and prints, once
// per second, every transform it receives: name, status, rate and latest value.
//
//   ostnav-listen [--host H] [--port P] [--seconds S] [--v2]

#include "core/clock.h"
#include "core/logging.h"
#include "igtl/transform_client.h"

#include <Eigen/Geometry>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <thread>

namespace {

using namespace ostnav;

constexpr const char* kUsage = R"(usage: ostnav-listen [--host H] [--port P] [--seconds S] [--v2]

Connects to an OpenIGTLink server and prints, once per second, each transform received: its
name, status, rate (Hz) and latest value (translation in mm, rotation as the quaternion
w x y z). Reconnects if the server goes away.

  --host H     server address (default 127.0.0.1)
  --port P     server port (default 18944)
  --seconds S  stop after S seconds (default: run until Ctrl-C)
  --v2         send a header-version-2 message first, so the server sends version 2 with each
               transform's status (without it a PLUS-style server sends only valid transforms)
  --help       print this help

Exit codes: 0 connected at least once, 1 never connected, 2 wrong command line.
)";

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
  auto fail = [](const std::string& why) {
    std::fprintf(stderr, "ostnav-listen: %s\n%s", why.c_str(), kUsage);
    std::exit(2);
  };
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) fail(arg + " needs a value");
      return argv[++i];
    };
    try {
      if (arg == "--help") {
        std::fputs(kUsage, stdout);
        std::exit(0);
      } else if (arg == "--host") {
        args.host = value();
      } else if (arg == "--port") {
        const std::string text = value();
        std::size_t used = 0;
        args.port = std::stoi(text, &used);
        if (used != text.size() || args.port < 1 || args.port > 65535) fail("bad port " + text);
      } else if (arg == "--seconds") {
        const std::string text = value();
        std::size_t used = 0;
        args.seconds = std::stod(text, &used);
        if (used != text.size() || !(args.seconds > 0)) fail("bad --seconds " + text);
      } else if (arg == "--v2") {
        args.v2 = true;
      } else {
        fail("unknown argument " + arg);
      }
    } catch (const std::logic_error&) {  // stoi/stod on text that is not a number
      fail("bad value for " + arg);
    }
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
