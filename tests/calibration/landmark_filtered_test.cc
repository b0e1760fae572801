// The filtered landmark rule (calibration/landmark_detector.h, LandmarkRule::kFiltered) on the
// virtual operating room's noise: the demo's stylus (8700340, tip 158 mm from its markers) and
// patient reference (8700339) measured as the simulated Vicra measures them (sim/
// marker_measurement.h: 0.25 mm RMS marker noise, the poses refitted), StylusToReference at
// 20 Hz. A tip held still in a divot while the shaft rocks 12 degrees either way must be taken
// within 1.5 s, near where it is; a tip sliding at 2 mm/s while rocking must never be taken; and
// PLUS's rule, on the same still tip, fires too seldom to use (the reason for the filtered one).
#include "calibration/landmark_detector.h"

#include "core/rigid_transform.h"
#include "ndi/rom_file.h"
#include "sim/marker_measurement.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include <cmath>
#include <iostream>
#include <optional>
#include <random>
#include <vector>

namespace ostnav::calibration {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRateHz = 20;           // the Vicra's
constexpr double kMarkerNoiseMm = 0.25;  // 3D RMS per marker: the Vicra's accuracy figure
const Eigen::Vector3d kTipInStylus(12.5, -4.0, -158.0);  // the demo's stylus
// The demo's divot (a fiducial screw of the phantom) and the shaft's direction there, tracker
// frame; the reference where the demo has it.
const Eigen::Vector3d kDivot(87.27, 101.76, -1077.66);
const Eigen::Vector3d kShaft = Eigen::Vector3d(-0.2414, 0.0966, 0.9656).normalized();

std::vector<Eigen::Vector3d> Markers(const char* rom) {
  return ndi::LoadRomFile(std::string(OSTNAV_SHARED_DIR) + "/data/plus/NdiToolDefinitions/" + rom)
      .geometry.markers_mm;
}

// StylusToTracker with the tip at `tip` and the tip-to-markers line along the shaft tilted by
// `rock_rad` about an axis across it.
Rigid3 StylusAt(const Eigen::Vector3d& tip, double rock_rad) {
  const Eigen::Vector3d across = kShaft.unitOrthogonal();
  const Eigen::Vector3d shaft = Eigen::AngleAxisd(rock_rad, across) * kShaft;
  Rigid3 pose = Rigid3::Identity();
  pose.linear() =
      Eigen::Quaterniond::FromTwoVectors(-kTipInStylus.normalized(), shaft).toRotationMatrix();
  pose.translation() = tip - pose.linear() * kTipInStylus;
  return pose;
}

// The demo's stylus and reference, measured with marker noise at 20 Hz from t = 0.
class NoisyVicra {
 public:
  NoisyVicra(unsigned seed, double marker_noise_mm)
      : marker_noise_mm_(marker_noise_mm),
        stylus_markers_(Markers("8700340.rom")),
        reference_markers_(Markers("8700339.rom")),
        reference_to_tracker_(
            FromRotationVector(Eigen::Vector3d(0, -kPi / 2, 0), Eigen::Vector3d(-40, -60, -900))),
        rng_(seed) {}

  // StylusToReference as measured, with the true stylus at `stylus_to_tracker`.
  TimedPose Measure(const Rigid3& stylus_to_tracker) {
    const Rigid3 stylus =
        sim::MeasureTool(stylus_markers_, stylus_to_tracker, marker_noise_mm_, rng_)
            .measured_tool_to_tracker;
    const Rigid3 reference =
        sim::MeasureTool(reference_markers_, reference_to_tracker_, marker_noise_mm_, rng_)
            .measured_tool_to_tracker;
    TimedPose pose;
    pose.transform = reference.inverse() * stylus;
    pose.status = PoseStatus::kOk;
    pose.timestamp_s = frame_ / kRateHz;
    ++frame_;
    return pose;
  }
  double time_s() const { return frame_ / kRateHz; }
  Eigen::Vector3d InReference(const Eigen::Vector3d& in_tracker) const {
    return reference_to_tracker_.inverse() * in_tracker;
  }

 private:
  double marker_noise_mm_;
  std::vector<Eigen::Vector3d> stylus_markers_, reference_markers_;
  Rigid3 reference_to_tracker_;
  std::mt19937_64 rng_;
  int frame_ = 0;
};

// The rock: 12 degrees either way, a swing every 0.7 s (as the demo's touch tour rocks).
double Rock(double t_s) {
  return 12 * kPi / 180 * std::sin(2 * kPi * t_s / 0.7);
}

struct Outcome {
  std::optional<double> detected_after_s;           // from the start of the dwell
  Eigen::Vector3d error = Eigen::Vector3d::Zero();  // landmark - truth (reference frame)
  int landmarks = 0;
};

// The tip comes down 10 mm along the shaft in 0.5 s, then stays in the divot for dwell_s while
// the shaft rocks, sliding at slide_mm_s across the shaft.
Outcome Touch(unsigned seed, const LandmarkDetectorOptions& options, double slide_mm_s,
              double dwell_s, double marker_noise_mm = kMarkerNoiseMm) {
  NoisyVicra vicra(seed, marker_noise_mm);
  LandmarkDetector detector(kTipInStylus, options);
  const Eigen::Vector3d slide = kShaft.unitOrthogonal().cross(kShaft);
  Outcome outcome;
  constexpr double kApproachS = 0.5;
  while (vicra.time_s() < kApproachS + dwell_s) {
    const double t = vicra.time_s();
    Eigen::Vector3d tip = kDivot;
    double rock = 0;
    if (t < kApproachS) {
      tip += kShaft * 10 * (1 - t / kApproachS);
    } else {
      tip += slide * slide_mm_s * (t - kApproachS);
      rock = Rock(t - kApproachS);
    }
    if (const auto landmark = detector.Add(vicra.Measure(StylusAt(tip, rock)))) {
      ++outcome.landmarks;
      if (!outcome.detected_after_s) {
        outcome.detected_after_s = landmark->time_s - kApproachS;
        outcome.error = landmark->position - vicra.InReference(tip);
      }
    }
  }
  return outcome;
}

constexpr int kTrials = 100;  // seeded touches per case

// A still tip rocked in the divot for 1.5 s: the filtered rule takes it in (nearly) every touch,
// within the 1.5 s, once, near the truth. Measured (seeds 1000-1099): 99 of 100 within 1.5 s,
// 1.11 s after the tip settled on average (the latest 1.40 s); the landmark within 0.56 mm of
// the truth (the mean of 24 tips that jitter about 0.7 mm per axis).
TEST(LandmarkFiltered, AStillTipRockedInADivotIsTakenWithinOneAndAHalfSeconds) {
  int taken = 0, more_than_once = 0;
  double latency_sum_s = 0, worst_latency_s = 0, worst_error_mm = 0;
  for (int seed = 1000; seed < 1000 + kTrials; ++seed) {
    const Outcome o = Touch(seed, FilteredLandmarkOptions(), /*slide_mm_s=*/0, /*dwell_s=*/1.5);
    if (!o.detected_after_s) continue;
    ++taken;
    more_than_once += o.landmarks > 1;
    latency_sum_s += *o.detected_after_s;
    worst_latency_s = std::max(worst_latency_s, *o.detected_after_s);
    worst_error_mm = std::max(worst_error_mm, o.error.norm());
  }
  std::cout << "[ measured ] filtered rule, still tip at 0.25 mm marker noise: " << taken << " of "
            << kTrials << " taken within 1.5 s, " << latency_sum_s / std::max(taken, 1)
            << " s on average (latest " << worst_latency_s << " s), worst error " << worst_error_mm
            << " mm\n";
  EXPECT_GE(taken, 97);
  EXPECT_EQ(more_than_once, 0);  // the separation rule: one landmark per divot
  EXPECT_LE(worst_latency_s, 1.5);
  EXPECT_LT(worst_error_mm, 0.75);
}

// The same touches under PLUS's rule: some tip of nearly every 1 s window strays more than
// 1.5 mm from the mean (measured: 12 of the 100 touches taken in 1.5 s), so it stays available but
// is not what a 0.25 mm tracker should use.
TEST(LandmarkFiltered, PlusRuleSeldomFiresAtTheSameNoise) {
  int taken = 0;
  for (int seed = 1000; seed < 1000 + kTrials; ++seed) {
    taken += Touch(seed, LandmarkDetectorOptions{}, 0, 1.5).detected_after_s.has_value();
  }
  std::cout << "[ measured ] PLUS's rule, still tip at 0.25 mm marker noise: " << taken << " of "
            << kTrials << " taken within 1.5 s\n";
  EXPECT_LT(taken, 40);
}

// A tip sliding across the divot's surface at 2 mm/s for 5 s while the shaft rocks: its 1.2 s
// windows drift 2.4 mm, over the 1 mm limit, and the noise seldom hides it (measured, seeds
// 5000-5099: 2 of 100 slides taken; 10 s slides: 14 of 300). PLUS's rule takes such a slide when
// the noise is low (a 1 s window spans 2 mm, every tip within 1.5 mm of the mean): at 0.05 mm
// marker noise it takes every slide and the filtered rule none.
TEST(LandmarkFiltered, ATipSlidingAtTwoMillimetresASecondIsNotTaken) {
  int taken = 0, plus_low_noise = 0, filtered_low_noise = 0;
  for (int seed = 5000; seed < 5000 + kTrials; ++seed) {
    taken +=
        Touch(seed, FilteredLandmarkOptions(), /*slide_mm_s=*/2.0, /*dwell_s=*/5.0).landmarks > 0;
    plus_low_noise += Touch(seed, LandmarkDetectorOptions{}, 2.0, 5.0, 0.05).landmarks > 0;
    filtered_low_noise += Touch(seed, FilteredLandmarkOptions(), 2.0, 5.0, 0.05).landmarks > 0;
  }
  std::cout << "[ measured ] tip sliding at 2 mm/s for 5 s, slides taken of " << kTrials
            << ": filtered rule " << taken << " at 0.25 mm marker noise, " << filtered_low_noise
            << " at 0.05 mm; PLUS's rule " << plus_low_noise << " at 0.05 mm\n";
  EXPECT_LE(taken, 5);
  EXPECT_EQ(filtered_low_noise, 0);
  EXPECT_GE(plus_low_noise, 90);
}

}  // namespace
}  // namespace ostnav::calibration
