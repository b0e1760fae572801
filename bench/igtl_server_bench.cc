// The tracking server's streaming path, end to end over loopback, at the design target's load:
// 400 Hz x 10 live tools x 8 clients.
//
//   measurement -> TransformRepository::UpdateLive (10 live tools) -> the 10 published transforms
//   computed from the repository -> FrameBus::Publish -> IgtlServer -> 8 loopback clients
//
// Each client thread reads with igtl::Connection and stamps every TRANSFORM as it is decoded; the
// message's timestamp is the measurement time of the update it belongs to (the repository carries
// the sample time through), so latency = receive time - measurement time, on the one process
// clock. Counters: p50/p99/max latency (us) over every message of every client, messages lost,
// and CPU (getrusage user+sys over wall time) for the whole process and for the server alone
// (the process minus the client threads' own RUSAGE_THREAD). Target: p99 under 1 ms on 2 cores.
#include "core/clock.h"
#include "core/transform_repository.h"
#include "igtl/connection.h"
#include "igtl/plus_transform.h"
#include "server/frame_bus.h"
#include "server/network/igtl_server.h"

#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace ostnav::server {
namespace {

constexpr int kTools = 10;
constexpr int kClients = 8;
constexpr double kRateHz = 400.0;

double CpuSeconds(int who) {
  rusage usage{};
  ::getrusage(who, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

// A reference and nine instruments with tips, as the server would hold them: ten live poses,
// published as the reference and each tip in reference coordinates.
struct Room {
  TransformRepository repository;
  std::vector<std::string> live;  // "Tool3ToTracker", ..., "ReferenceToTracker"
  std::vector<std::pair<std::string, std::string>> published;  // (from, to)
  std::vector<std::string> published_names;

  Room() {
    for (int i = 0; i < kTools - 1; ++i) {
      std::string tool = "Tool";
      tool += std::to_string(i);
      repository.SetStatic(tool + "TipTo" + tool,
                           FromRotationVector({0, 0, 0.1 * i}, {0, 0, 150.0 + i}));
      live.push_back(tool + "ToTracker");
      published.emplace_back(tool + "Tip", "Reference");
    }
    live.push_back("ReferenceToTracker");
    published.emplace_back("Reference", "Tracker");
    for (const std::string& name : live) repository.DeclareLive(name, 0.1);
    for (const auto& [from, to] : published) published_names.push_back(from + "To" + to);
  }

  // One measurement of every tool at time t_s, then the frame the server would publish.
  PublishedFrame Update(std::uint64_t sequence, double t_s) {
    for (std::size_t i = 0; i < live.size(); ++i) {
      TimedPose sample;
      sample.transform = FromRotationVector({0.3, 0.01 * static_cast<double>(sequence % 100), 0.2},
                                            {10.0 * static_cast<double>(i), -30.0, -1500.0});
      sample.status = PoseStatus::kOk;
      sample.timestamp_s = t_s;
      repository.UpdateLive(live[i], sample);
    }
    PublishedFrame frame;
    frame.sequence = sequence;
    frame.time_s = NowSeconds();
    frame.trigger = "bench";
    for (std::size_t i = 0; i < published.size(); ++i) {
      const TransformResult result =
          repository.Get(published[i].first, published[i].second, frame.time_s);
      frame.transforms.push_back({published_names[i], result.pose, result.reason});
    }
    return frame;
  }
};

void BM_StreamToEightClients(benchmark::State& state) {
  const double seconds = static_cast<double>(state.range(0));
  const std::uint64_t frames = static_cast<std::uint64_t>(seconds * kRateHz);
  std::vector<double> latencies_us;
  std::uint64_t expected_messages = 0, received_messages = 0;
  double worst_publish_us = 0, process_cpu = 0, client_cpu = 0, wall = 0;

  for (auto _ : state) {
    Room room;
    FrameBus bus;
    IgtlServerOptions options;
    options.config.port = 0;
    IgtlServer server(options, {});
    server.Start();
    FrameBus::Subscription subscription =
        bus.Subscribe([&server](const PublishedFrame& frame) { server.Publish(frame); });

    std::mutex results_mutex;
    std::atomic<int> ready{0};
    std::atomic<bool> done{false};
    std::vector<std::thread> clients;
    for (int c = 0; c < kClients; ++c) {
      clients.emplace_back([&] {
        std::vector<double> mine;
        mine.reserve(frames * kTools);
        const double cpu_before = CpuSeconds(RUSAGE_THREAD);
        igtl::Connection connection = igtl::Connection::Connect("127.0.0.1", server.port(), 2.0);
        ++ready;
        std::uint64_t count = 0;
        while (count < frames * kTools && !done.load()) {
          const auto message = connection.Receive(0.2);
          if (!message) continue;
          const double now_s = NowSeconds();
          const double measured_s =
              ProcessSecondsFromUnixSeconds(FromIgtlTimestamp(message->timestamp));
          mine.push_back((now_s - measured_s) * 1e6);
          ++count;
        }
        const double cpu = CpuSeconds(RUSAGE_THREAD) - cpu_before;
        std::lock_guard lock(results_mutex);
        latencies_us.insert(latencies_us.end(), mine.begin(), mine.end());
        received_messages += count;
        client_cpu += cpu;
      });
    }
    while (ready.load() < kClients || server.connected_clients() < kClients) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }

    const double cpu_start = CpuSeconds(RUSAGE_SELF);
    const double start_s = NowSeconds();
    for (std::uint64_t k = 1; k <= frames; ++k) {
      const double due_s = start_s + static_cast<double>(k) / kRateHz;
      while (NowSeconds() < due_s) std::this_thread::sleep_for(std::chrono::microseconds(100));
      const double t_s = NowSeconds();  // the measurement arrives now
      const PublishedFrame frame = room.Update(k, t_s);
      const double before_s = NowSeconds();
      bus.Publish(frame);
      worst_publish_us = std::max(worst_publish_us, (NowSeconds() - before_s) * 1e6);
    }
    // Let the last frames arrive (bounded), then stop the clients.
    const double drain_deadline_s = NowSeconds() + 2.0;
    while (NowSeconds() < drain_deadline_s) {
      {
        std::lock_guard lock(results_mutex);
        if (received_messages == frames * kTools * kClients) break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      bool all_done = true;
      for (const ClientCounters& c : server.Clients()) all_done &= c.frames_sent >= frames;
      if (all_done) break;
    }
    done = true;
    for (std::thread& client : clients) client.join();
    wall = NowSeconds() - start_s;
    process_cpu = CpuSeconds(RUSAGE_SELF) - cpu_start;
    expected_messages = frames * kTools * kClients;
    subscription.Reset();
    server.Stop();
  }

  std::sort(latencies_us.begin(), latencies_us.end());
  auto quantile = [&](double q) {
    if (latencies_us.empty()) return 0.0;
    return latencies_us[static_cast<std::size_t>(q * static_cast<double>(latencies_us.size() - 1))];
  };
  state.counters["p50_us"] = quantile(0.50);
  state.counters["p99_us"] = quantile(0.99);
  state.counters["max_us"] = latencies_us.empty() ? 0.0 : latencies_us.back();
  state.counters["messages"] = static_cast<double>(received_messages);
  state.counters["lost"] = static_cast<double>(expected_messages - received_messages);
  state.counters["worst_publish_us"] = worst_publish_us;
  state.counters["cpu_process"] = process_cpu / wall;  // 1.0 = one core busy
  state.counters["cpu_server"] = (process_cpu - client_cpu) / wall;
}
BENCHMARK(BM_StreamToEightClients)
    ->Arg(3)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace ostnav::server

BENCHMARK_MAIN();
