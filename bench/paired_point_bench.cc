// Paired-point registration: 6 fiducials (a skull-screw registration) and 50 points, with and
// without leave-one-out, 1,000 points without it (the size of an ICP correspondence set), and
// the TRE prediction. Points spread over about 200 mm, FLE 0.5 mm RMS (seeded). Each
// registration benchmark also reports its FRE (mm) as a counter.
#include "registration/paired_point.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

namespace {

using namespace ostnav::registration;

struct Pairs {
  std::vector<Eigen::Vector3d> moving, fixed;
};

Pairs MakePairs(int count) {
  std::mt19937 random(42);
  std::uniform_real_distribution<double> coordinate(-100, 100);
  std::normal_distribution<double> noise(0, 0.5 / std::sqrt(3.0));
  ostnav::Rigid3 moving_to_fixed =
      ostnav::FromRotationVector(Eigen::Vector3d(0.3, -1.2, 0.7), Eigen::Vector3d(15, -240, 80));
  Pairs pairs;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d p(coordinate(random), coordinate(random), coordinate(random));
    pairs.moving.push_back(p + Eigen::Vector3d(noise(random), noise(random), noise(random)));
    pairs.fixed.push_back(moving_to_fixed * p);
  }
  return pairs;
}

// Arguments: number of points, leave-one-out (0 or 1).
void BM_RegisterPairedPoints(benchmark::State& state) {
  const Pairs pairs = MakePairs(static_cast<int>(state.range(0)));
  const PairedPointOptions options{.leave_one_out = state.range(1) != 0};
  double fre_mm = 0;
  for (auto _ : state) {
    const PairedPointResult result = RegisterPairedPoints(pairs.moving, pairs.fixed, {}, options);
    benchmark::DoNotOptimize(result.moving_to_fixed);
    fre_mm = result.fre_mm;
  }
  state.counters["fre_mm"] = fre_mm;
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_RegisterPairedPoints)
    ->ArgNames({"points", "loo"})
    ->Args({6, 0})
    ->Args({6, 1})
    ->Args({50, 0})
    ->Args({50, 1})
    ->Args({1000, 0})
    ->Unit(benchmark::kMicrosecond);

void BM_PredictTreRms(benchmark::State& state) {
  const Pairs pairs = MakePairs(static_cast<int>(state.range(0)));
  const Eigen::Vector3d target(20, -30, -150);
  double tre_mm = 0;
  for (auto _ : state) {
    tre_mm = PredictTreRms(pairs.fixed, 0.5, target);
    benchmark::DoNotOptimize(tre_mm);
  }
  state.counters["tre_mm"] = tre_mm;
}
BENCHMARK(BM_PredictTreRms)->ArgName("fiducials")->Arg(6)->Arg(50)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
