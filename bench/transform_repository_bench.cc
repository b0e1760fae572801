// Transform repository: cost of the calls on the streaming path, in ns per call.
//   Get     StylusTip -> Stylus -> Tracker -> Reference (one static, two live edges), latest
//   GetAt   the same path, each live part interpolated between two samples
//   UpdateLive  one sample appended (validation, projection, ring buffer)
//   GetWhileWriting  Get while another thread updates both live edges as fast as it can: how much
//                    readers and the writer block each other (per-edge lock)
#include "core/transform_repository.h"

#include <benchmark/benchmark.h>

#include <atomic>
#include <thread>

namespace ostnav {
namespace {

TimedPose Sample(const Rigid3& transform, double timestamp_s) {
  TimedPose pose;
  pose.transform = transform;
  pose.timestamp_s = timestamp_s;
  pose.status = PoseStatus::kOk;
  return pose;
}

const Rigid3 kStylusToTracker = FromRotationVector({0.4, -1.1, 0.7}, {120, -45, -1450});
const Rigid3 kReferenceToTracker = FromRotationVector({-0.2, 0.5, 2.1}, {-60, 30, -1510});

// The operating room with 1,000 samples (2.5 s at 400 Hz) per live transform.
void Populate(TransformRepository& repo) {
  repo.SetStatic("StylusTipToStylus", FromRotationVector({0.01, -0.02, 0.3}, {1.2, -0.5, 160.3}));
  repo.SetStatic("ImageToReference", FromRotationVector({1.2, 0.3, -0.4}, {-80, 25, 310}));
  repo.DeclareLive("StylusToTracker", 1e9);
  repo.DeclareLive("ReferenceToTracker", 1e9);
  repo.DeclareLive("HMDToTracker", 1e9);
  for (int i = 0; i < 1000; ++i) {
    const double t = 0.0025 * i;
    repo.UpdateLive("StylusToTracker", Sample(kStylusToTracker, t));
    repo.UpdateLive("ReferenceToTracker", Sample(kReferenceToTracker, t));
    repo.UpdateLive("HMDToTracker", Sample(Rigid3::Identity(), t));
  }
}

void BM_Get(benchmark::State& state) {
  TransformRepository repo;
  Populate(repo);
  for (auto _ : state) {
    TransformResult result = repo.Get("StylusTip", "Reference", 2.5);
    benchmark::DoNotOptimize(result);
  }
}
BENCHMARK(BM_Get);

void BM_GetAt(benchmark::State& state) {
  TransformRepository repo;
  Populate(repo);
  for (auto _ : state) {
    TransformResult result = repo.GetAt("StylusTip", "Reference", 1.23456);
    benchmark::DoNotOptimize(result);
  }
}
BENCHMARK(BM_GetAt);

void BM_UpdateLive(benchmark::State& state) {
  TransformRepository repo;
  Populate(repo);
  double t = 10.0;
  for (auto _ : state) {
    t += 1e-6;
    repo.UpdateLive("StylusToTracker", Sample(kStylusToTracker, t));
  }
}
BENCHMARK(BM_UpdateLive);

void BM_GetWhileWriting(benchmark::State& state) {
  TransformRepository repo;
  Populate(repo);
  std::atomic<bool> stop{false};
  std::atomic<long> updates{0};
  std::thread writer([&] {
    double t = 10.0;
    while (!stop.load(std::memory_order_relaxed)) {
      t += 1e-6;
      repo.UpdateLive("StylusToTracker", Sample(kStylusToTracker, t));
      repo.UpdateLive("ReferenceToTracker", Sample(kReferenceToTracker, t));
      updates.fetch_add(2, std::memory_order_relaxed);
    }
  });
  for (auto _ : state) {
    TransformResult result = repo.Get("StylusTip", "Reference", 20.0);
    benchmark::DoNotOptimize(result);
  }
  stop = true;
  writer.join();
  state.counters["writer_updates"] = static_cast<double>(updates.load());
}
BENCHMARK(BM_GetWhileWriting)->UseRealTime();

}  // namespace
}  // namespace ostnav

BENCHMARK_MAIN();
