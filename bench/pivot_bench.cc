// Pivot calibration of 1,000 poses (about 17 s at 60 Hz): the algebraic closed form (target
// under 1 ms), RANSAC, and RANSAC or the closed form followed by the Ceres refinement. The
// poses: a stylus tilted up to 35 degrees around a divot, 0.25 mm translation noise per axis,
// 0.086 deg rotation noise per axis, 5 % gross outliers (seeded). Each benchmark also reports the
// tip error against the ground truth (mm) as a counter.
#include "calibration/pivot_calibration.h"

#include "core/rigid_transform.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

namespace {

using ostnav::FromRotationVector;
using ostnav::PoseStatus;
using ostnav::RadiansFromDegrees;
using ostnav::TimedPose;
using namespace ostnav::calibration;

const Eigen::Vector3d kTipInTool(12.5, -4.0, -158.0);
const Eigen::Vector3d kPivotInTracker(40.0, -25.0, -1200.0);

std::vector<TimedPose> MakePoses(int count) {
  std::mt19937 random(42);
  std::uniform_real_distribution<double> unit(0, 1);
  std::normal_distribution<double> translation_noise(0, 0.25);
  std::normal_distribution<double> rotation_noise(0, 0.0015);
  std::normal_distribution<double> normal(0, 1);
  const Eigen::Matrix3d mean_orientation =
      FromRotationVector(Eigen::Vector3d(0.3, -2.2, 0.4)).linear();
  std::vector<TimedPose> poses;
  for (int i = 0; i < count; ++i) {
    const double tilt = RadiansFromDegrees(35) * std::sqrt(unit(random));
    const double direction = 2 * 3.14159265358979 * unit(random);
    const double spin = RadiansFromDegrees(60) * (2 * unit(random) - 1);
    const Eigen::Matrix3d rotation =
        FromRotationVector(tilt * Eigen::Vector3d(std::cos(direction), std::sin(direction), 0))
            .linear() *
        mean_orientation * FromRotationVector(spin * Eigen::Vector3d::UnitZ()).linear();
    TimedPose pose;
    pose.status = PoseStatus::kOk;
    pose.transform.linear() = rotation * FromRotationVector(Eigen::Vector3d(rotation_noise(random),
                                                                            rotation_noise(random),
                                                                            rotation_noise(random)))
                                             .linear();
    pose.transform.translation() =
        kPivotInTracker - rotation * kTipInTool +
        Eigen::Vector3d(translation_noise(random), translation_noise(random),
                        translation_noise(random));
    if (unit(random) < 0.05) {  // the tip slipped out of the divot by 3-30 mm
      const Eigen::Vector3d direction_of_slip(normal(random), normal(random), normal(random));
      pose.transform.translation() += (3 + 27 * unit(random)) * direction_of_slip.normalized();
    }
    poses.push_back(pose);
  }
  return poses;
}

void RunPivot(benchmark::State& state, PivotMethod method, bool refine) {
  const std::vector<TimedPose> poses = MakePoses(static_cast<int>(state.range(0)));
  PivotOptions options;
  options.method = method;
  options.refine = refine;
  PivotResult result;
  for (auto _ : state) {
    result = CalibratePivot(poses, options);
    benchmark::DoNotOptimize(result.tip_in_tool_mm);
  }
  state.counters["tip_error_mm"] = (result.tip_in_tool_mm - kTipInTool).norm();
  state.counters["rms_mm"] = result.rms_mm;
  state.counters["inliers"] = result.inlier_count;
}

void BM_PivotAlgebraic(benchmark::State& state) {
  RunPivot(state, PivotMethod::kAlgebraic, false);
}
void BM_PivotSphereFit(benchmark::State& state) {
  RunPivot(state, PivotMethod::kSphereFit, false);
}
void BM_PivotSigmaRejection(benchmark::State& state) {
  RunPivot(state, PivotMethod::kSigmaRejection, false);
}
void BM_PivotRansac(benchmark::State& state) {
  RunPivot(state, PivotMethod::kRansac, false);
}
void BM_PivotAlgebraicCeres(benchmark::State& state) {
  RunPivot(state, PivotMethod::kAlgebraic, true);
}
void BM_PivotRansacCeres(benchmark::State& state) {
  RunPivot(state, PivotMethod::kRansac, true);
}

BENCHMARK(BM_PivotAlgebraic)->Arg(1000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PivotSphereFit)->Arg(1000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PivotSigmaRejection)->Arg(1000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PivotRansac)->Arg(1000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PivotAlgebraicCeres)->Arg(1000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PivotRansacCeres)->Arg(1000)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
