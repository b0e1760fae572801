// The cost of fusing one tool seen by three sources (the Polaris and two AprilTag cameras), per
// source sample: the conversion to the output's frames through the static calibrations
// (repository paths), the time alignment, the information-form fusion on SE(3) and the handover
// bookkeeping (server/fusion.h). Samples arrive as in the demo room: NDI at 20 Hz, the cameras at
// 15 Hz each; every sample carries a covariance. BM_FuseHandover adds a source lost and found
// every 30 samples, so the eased handover runs too.
#include "server/fusion.h"

#include "core/rigid_transform.h"
#include "core/transform_repository.h"

#include <benchmark/benchmark.h>

#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace {

using namespace ostnav;
using namespace ostnav::server;

constexpr double kPi = 3.14159265358979323846;

Rigid3 Pose(const Eigen::Vector3d& rotation_deg, const Eigen::Vector3d& translation_mm) {
  return FromRotationVector(rotation_deg * kPi / 180, translation_mm);
}

struct Room {
  TransformRepository repository;
  Fusion fusion;
  Rigid3 reference_to_tracker = Pose({0, -90, 0}, {-40, -30, -900});
  Rigid3 cam_to_tracker[2] = {Pose({0, 45, 0}, {-700, 0, -250}), Pose({0, -45, 0}, {700, 0, -250})};

  static FusionConfig Config() {
    FusionConfig config;
    config.output = TransformName("Reference", "Tracker");
    config.sources = {{"Polaris", TransformName("Reference", "Tracker")},
                      {"CamA", TransformName("Reference", "CamA")},
                      {"CamB", TransformName("Reference", "CamB")}};
    return config;
  }

  Room() : fusion({Config()}) {
    repository.SetStatic("CamAToTracker", cam_to_tracker[0]);
    repository.SetStatic("CamBToTracker", cam_to_tracker[1]);
    fusion.AddSource("Polaris", {{"ReferenceToTracker", 0.15}});
    fusion.AddSource("CamA", {{"ReferenceToCamA", 0.2}});
    fusion.AddSource("CamB", {{"ReferenceToCamB", 0.2}});
    for (const LiveTransformSpec& spec : fusion.Outputs()) {
      repository.DeclareLive(spec.name, spec.validity_window_s);
    }
    fusion.Check(repository);
  }

  // The k-th sample of the stream: which source, and its noisy pose in its own frames.
  struct Event {
    std::string device;
    LiveSample sample;
  };
  std::vector<Event> Stream(int count, int lose_every) {
    std::mt19937 rng(3);
    std::normal_distribution<double> mm(0, 0.2), rad(0, 0.002);
    std::vector<Event> events;
    double t_ndi = 0, t_cam[2] = {0.01, 0.03};
    for (int k = 0; k < count; ++k) {
      // The next source in time.
      int which = 0;
      double t = t_ndi;
      for (int c = 0; c < 2; ++c) {
        if (t_cam[c] < t) {
          t = t_cam[c];
          which = c + 1;
        }
      }
      const Rigid3 noise = FromRotationVector(Eigen::Vector3d(rad(rng), rad(rng), rad(rng)),
                                              Eigen::Vector3d(mm(rng), mm(rng), mm(rng)));
      Event event;
      TimedPose pose;
      pose.timestamp_s = t;
      pose.status = PoseStatus::kOk;
      PoseCovariance covariance = PoseCovariance::Identity() * 0.04;
      covariance.topLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() * 4e-6;
      pose.covariance = covariance;
      if (which == 0) {
        event.device = "Polaris";
        event.sample.transform_name = "ReferenceToTracker";
        pose.transform = noise * reference_to_tracker;
        t_ndi += 0.05;
      } else {
        const int c = which - 1;
        event.device = c == 0 ? "CamA" : "CamB";
        event.sample.transform_name = c == 0 ? "ReferenceToCamA" : "ReferenceToCamB";
        pose.transform = noise * cam_to_tracker[c].inverse() * reference_to_tracker;
        t_cam[c] += 1.0 / 15;
        // CamB loses the tool for a while, every lose_every samples.
        if (lose_every > 0 && c == 1 && (k / lose_every) % 2 == 1) {
          pose.status = PoseStatus::kMissing;
          pose.covariance.reset();
        }
      }
      event.sample.pose = pose;
      events.push_back(event);
    }
    return events;
  }
};

void RunFusion(benchmark::State& state, int lose_every) {
  auto room = std::make_unique<Room>();
  const std::vector<Room::Event> events = room->Stream(20000, lose_every);
  size_t k = 0;
  int64_t ok = 0;
  for (auto _ : state) {
    if (k == events.size()) {
      state.PauseTiming();
      room = std::make_unique<Room>();  // times must increase: the stream again on a new one
      k = 0;
      state.ResumeTiming();
    }
    const Room::Event& event = events[k++];
    const std::optional<LiveSample> out =
        room->fusion.Fuse(event.device, event.sample, room->repository);
    benchmark::DoNotOptimize(out);
    ok += out && out->pose.ok() ? 1 : 0;
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
  // Every sample gives an OK output in this room (NDI always sees the tool).
  state.counters["ok_fraction"] = static_cast<double>(ok) / static_cast<double>(state.iterations());
}

void BM_FuseThreeSources(benchmark::State& state) {
  RunFusion(state, 0);
}
BENCHMARK(BM_FuseThreeSources)->Unit(benchmark::kMicrosecond);

void BM_FuseHandover(benchmark::State& state) {
  RunFusion(state, 30);
}
BENCHMARK(BM_FuseHandover)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
