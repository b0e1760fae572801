// ICP of 1,000 collected points (0.25 mm noise per axis, 5 % outliers) onto the synthetic head of
// about 200k triangles, starting 10 deg / 10 mm off (about the surface centroid), one thread.
// The closest-point tree is built once outside the timed loop; its build time is BM_BuildTree.
// Counters: the achieved rotation error (deg) and translation error at the surface centroid (mm),
// and the iterations, averaged over the 10 cases cycled through. For reference, the Cramer-Rao
// bound of this surface for 950 inliers with 0.25 mm noise is 0.055 deg RMS rotation and
// 0.033 mm RMS at the surface centroid (sigma^2 (J^T J)^-1 of the point-to-plane Jacobian).
// Measured 2026-12-13 on the shared 2-core machine at load 15-25 (wall time there is 3x the CPU
// time; compare CPU): BM_IcpPointToPlaneTukey/150 8.2 ms CPU (before the bounded searches, the
// surface cells and the adaptive gathering reach: 11.2 ms), 9.7 iterations, 0.054 deg /
// 0.029 mm. The tree with its surface cells builds in about 120 ms CPU (before: 56 ms).
// Measured 2026-12-13 12:40 at load 7.5-11 (interleaved with the previous build): /150 5.41 and
// 5.87 ms (before: 6.64 and 6.30 ms), 9.03 iterations (before 9.74), 0.054 deg / 0.029 mm
// unchanged; callgrind, the 10 cases once each: 19.2 M instructions per registration (before
// 20.1 M) from the Anderson-accelerated coarse phase and a gathering reach of 0.3 instead of
// 0.5 times the last move (registration/icp.cc). Of those 19.2 M: coarse phase 6.0 M, fine
// phase 8.7 M (in the first cases, before: its first, cold pass 3.7 M, the gathering pass
// 4.9-7.4 M, later passes 0.9-1.1 M), the final pass 2.4 M, of which about 1.5 M are the 50
// outliers 3-20 mm off the skin (about 30 k instructions each, with or without the exact answer
// as hint: the search ball is that wide).
// Measured 2026-12-13 16:00 at load 8-15 (callgrind over the 10 cases of /150 once each, and CPU
// time of the old and new binaries run alternately): 18.0 M instructions per registration
// (before 19.2 M): -4.8 % from a flat cylinder about each leaf's mean normal in the tree search
// (registration/closest_point.cc; the outliers of the final pass visit 37 leaves each without
// it), -1.5 % from not zeroing the gathering buffer of each query; iterations and accuracy
// unchanged (0.054 deg / 0.029 mm, the same poses). CPU time about 5 % lower, within the noise of
// the loaded machine. Tried and not kept: the balls of each surface cube's list copied beside it
// as float arrays and tested 8 at a time with SSE (-10 % instructions but 5-10 % slower: 19 MB
// more to read), per-triangle plane+ball bounds for searches wider than 1 or 3 mm (0 and -0.4 %),
// the mesh index moved out of the 104-byte triangle (+4 % instructions).
// Measured 2026-12-13 18:25 on the idle machine (load 0.1-1; the session-5 binary and the new one
// run alternately, 16 rounds of --benchmark_min_time=0.4): /150 median 5.53 -> 3.66 ms, faster in
// 16 of 16 rounds; 0.054 deg / 0.029 mm unchanged, 9.06 -> 9.32 iterations. From: the coarse
// phase's closest points approximate (up to 1.5 times the nearest distance) while its steps
// exceed 10 times its tolerance (IcpOptions::coarse_relative_error; BM_IcpExactCoarse keeps them
// exact: 4.41 ms against 3.77 ms in one interleaved run), each pass prefetching the surface cells
// of the next queries (registration/icp.cc), cell lists scanned ball-nearest first (half the
// exact triangle tests), the answer's normal taken from the triangle just tested instead of a
// table by mesh index (one cache miss per query), the nearest ball kept in a register. Per pass
// (an in-process harness alternating cases, not kept): first coarse pass 0.32 ms, the other coarse
// passes 0.55 ms in all, first fine pass 0.78, the gathering pass 0.96, later passes 0.17, the
// final pass 0.66 (of which most are the 50 outliers: a search 3-20 mm off the skin visits about
// 92 tree nodes and 10 leaves). Tried and not kept: cubes of 1.5 or 2.5 mean edges (2-4 % slower,
// before the prefetching), gathering neighbourhoods already in the first fine pass (3-14 % slower),
// a cylinder bound on inner nodes of up to 256 triangles (1 %, within noise), prefetching each
// cache line once (9 % slower: the branches cost more than the repeated requests), prefetching the
// far child's node.
#include "registration/closest_point.h"
#include "registration/icp.h"
#include "tests/support/test_surfaces.h"

#include <benchmark/benchmark.h>

#include <random>

namespace ostnav::registration {
namespace {

struct Setup {
  TriangleMesh mesh = MakeHeadSurface(200000);
  ClosestPointTree tree{mesh};
  Eigen::Vector3d centroid = SurfaceCentroid(mesh);
  Rigid3 truth =
      FromRotationVector(Eigen::Vector3d(0.3, -0.5, 0.2), Eigen::Vector3d(40, -25, 15)).inverse();
};

const Setup& GetSetup() {
  static const Setup setup;
  return setup;
}

struct Case {
  std::vector<Eigen::Vector3d> points;  // points frame
  Rigid3 initial;
};

std::vector<Case> MakeCases(int n, double angle_deg, double distance_mm) {
  const Setup& s = GetSetup();
  std::vector<Case> cases;
  for (int k = 0; k < n; ++k) {
    Case c;
    for (const Eigen::Vector3d& p : SampleFacePoints(s.mesh, 1000, 0.25, 0.05, 100 + k).points) {
      c.points.push_back(s.truth.inverse() * p);
    }
    std::mt19937 rng(200 + k);
    c.initial = RandomMotion(RadiansFromDegrees(angle_deg), distance_mm, s.centroid, rng) * s.truth;
    cases.push_back(std::move(c));
  }
  return cases;
}

void BM_BuildTree(benchmark::State& state) {
  const Setup& s = GetSetup();
  for (auto _ : state) {
    ClosestPointTree tree(s.mesh);
    benchmark::DoNotOptimize(&tree);
  }
  state.counters["triangles"] = static_cast<double>(s.mesh.triangles.size());
}
BENCHMARK(BM_BuildTree)->Unit(benchmark::kMillisecond);

void RunIcp(benchmark::State& state, const IcpOptions& options, double angle_deg,
            double distance_mm) {
  const Setup& s = GetSetup();
  const std::vector<Case> cases = MakeCases(10, angle_deg, distance_mm);
  double rotation_deg = 0, centroid_mm = 0, iterations = 0, coarse = 0, converged = 0, runs = 0;
  size_t k = 0;
  for (auto _ : state) {
    const Case& c = cases[k++ % cases.size()];
    const IcpResult result = RegisterPointsToSurface(c.points, s.tree, c.initial, options);
    benchmark::DoNotOptimize(result.points_to_surface.matrix().data());
    state.PauseTiming();
    rotation_deg += DegreesFromRadians(
        RotationAngleBetween(result.points_to_surface.linear(), s.truth.linear()));
    centroid_mm +=
        (result.points_to_surface * (s.truth.inverse() * s.centroid) - s.centroid).norm();
    iterations += result.iterations;
    coarse += result.coarse_iterations;
    converged += result.converged;
    runs += 1;
    state.ResumeTiming();
  }
  state.counters["rotation_error_deg"] = rotation_deg / runs;
  state.counters["translation_error_mm"] = centroid_mm / runs;
  state.counters["iterations"] = iterations / runs;
  state.counters["coarse_iterations"] = coarse / runs;
  state.counters["converged_fraction"] = converged / runs;
}

// The argument is IcpOptions::coarse_max_points (default 150; 0: the coarse phase uses all 1,000
// points).
void BM_IcpPointToPlaneTukey(benchmark::State& state) {
  IcpOptions options;
  options.coarse_max_points = static_cast<int>(state.range(0));
  RunIcp(state, options, 10, 10);
}
BENCHMARK(BM_IcpPointToPlaneTukey)
    ->Arg(300)
    ->Arg(150)
    ->Arg(100)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond);

// The coarse phase's closest points exact throughout (IcpOptions::coarse_relative_error 0).
void BM_IcpExactCoarse(benchmark::State& state) {
  IcpOptions options;
  options.coarse_relative_error = 0;
  RunIcp(state, options, 10, 10);
}
BENCHMARK(BM_IcpExactCoarse)->Unit(benchmark::kMillisecond);

void BM_IcpPointToPlaneTukey20(benchmark::State& state) {
  RunIcp(state, IcpOptions{}, 20, 20);
}
BENCHMARK(BM_IcpPointToPlaneTukey20)->Unit(benchmark::kMillisecond);

void BM_IcpTrimmedOnly(benchmark::State& state) {
  IcpOptions options;
  options.kernel = RobustKernel::kNone;
  RunIcp(state, options, 10, 10);
}
BENCHMARK(BM_IcpTrimmedOnly)->Unit(benchmark::kMillisecond);

void BM_IcpPointToPoint(benchmark::State& state) {
  IcpOptions options;
  options.metric = IcpMetric::kPointToPoint;  // as in the test: it converges only linearly
  options.max_iterations = 1000;
  options.rotation_tolerance_rad = 1e-4;
  options.translation_tolerance_mm = 1e-2;
  RunIcp(state, options, 10, 10);
}
BENCHMARK(BM_IcpPointToPoint)->Unit(benchmark::kMillisecond);

// One closest-point query near the skin, cold (no hint) and with the previous answer as hint.
void BM_ClosestPointQuery(benchmark::State& state) {
  const Setup& s = GetSetup();
  std::mt19937 rng(5);
  std::vector<Eigen::Vector3d> queries = SampleSurface(s.mesh, 4096, rng);
  std::normal_distribution<double> off(0, 1);
  for (Eigen::Vector3d& q : queries) q += Eigen::Vector3d(off(rng), off(rng), off(rng));
  std::vector<int> hints(queries.size(), -1);
  const bool hinted = state.range(0) != 0;
  if (hinted) {
    for (size_t i = 0; i < queries.size(); ++i) hints[i] = s.tree.Closest(queries[i]).triangle;
  }
  size_t i = 0;
  for (auto _ : state) {
    const size_t k = i++ % queries.size();
    benchmark::DoNotOptimize(s.tree.Closest(queries[k], hints[k]));
  }
}
BENCHMARK(BM_ClosestPointQuery)->Arg(0)->Arg(1)->Unit(benchmark::kNanosecond);

}  // namespace
}  // namespace ostnav::registration

BENCHMARK_MAIN();
