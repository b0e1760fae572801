// The pre-operative pipeline's steps on the procedural phantom (160 x 128 x 84 voxels): bone
// threshold, surface (flying edges + smoothing + decimation), fiducial search.
#include "preop/fiducials.h"
#include "preop/phantom.h"
#include "preop/segmentation.h"
#include "preop/surface.h"

#include <benchmark/benchmark.h>

namespace {

using namespace ostnav::preop;

const Phantom& BenchPhantom() {
  static const Phantom phantom = MakePelvisPhantom();
  return phantom;
}

void BM_ThresholdBone(benchmark::State& state) {
  const CtVolume& ct = BenchPhantom().ct;
  for (auto _ : state) benchmark::DoNotOptimize(Threshold(ct, 400, 1e9f).labels.data());
}
BENCHMARK(BM_ThresholdBone)->Unit(benchmark::kMillisecond);

void BM_BoneSurface(benchmark::State& state) {
  const LabelMap labels = Threshold(BenchPhantom().ct, 400, 1e9f);
  SurfaceOptions options;
  options.keep_fraction = 0.3;
  std::size_t triangles = 0;
  for (auto _ : state) triangles = SurfaceFromLabels(labels, 1, options).triangles.size();
  state.counters["triangles"] = static_cast<double>(triangles);
}
BENCHMARK(BM_BoneSurface)->Unit(benchmark::kMillisecond);

void BM_FindFiducials(benchmark::State& state) {
  const CtVolume& ct = BenchPhantom().ct;
  std::size_t found = 0;
  for (auto _ : state) found = FindFiducials(ct).fiducials.size();
  state.counters["fiducials"] = static_cast<double>(found);
}
BENCHMARK(BM_FindFiducials)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
