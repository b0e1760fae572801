// Hands-free landmark detection on a simulated stylus that visits divots, pivots in some, holds
// still in one, travels between them and drops out of view once.
#include "calibration/landmark_detector.h"

#include "core/rigid_transform.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <vector>

namespace ostnav::calibration {
namespace {

const Eigen::Vector3d kTipInStylus(0.5, -1.0, -160.0);
constexpr double kRateHz = 20;  // PLUS's assumed input rate

class StylusSimulation {
 public:
  explicit StylusSimulation(std::uint32_t seed) : random_(seed) {}

  // The stylus pivots about `divot` for `seconds`: its tilt from the divot's normal swings
  // between 10 and 30 degrees while it turns around (a sweep of the stylus origin of ~90 mm).
  void Pivot(const Eigen::Vector3d& divot, double seconds) {
    for (int i = 0; i < static_cast<int>(seconds * kRateHz); ++i) {
      const double phase = 2 * M_PI * i / (2.0 * kRateHz);  // one turn per 2 s
      const double tilt = (20 + 10 * std::sin(3 * phase)) * M_PI / 180;
      const Eigen::Matrix3d rotation = (Eigen::AngleAxisd(phase, Eigen::Vector3d::UnitZ()) *
                                        Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()))
                                           .toRotationMatrix();
      Emit(rotation, divot - rotation * kTipInStylus);
    }
  }
  // The tip held still in `divot` without moving the shaft.
  void Hold(const Eigen::Vector3d& divot, double seconds) {
    const Eigen::Matrix3d rotation =
        Eigen::AngleAxisd(20 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
    for (int i = 0; i < static_cast<int>(seconds * kRateHz); ++i) {
      Emit(rotation, divot - rotation * kTipInStylus);
    }
  }
  // Travels in a straight line from one point to another, tip first.
  void Travel(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double seconds) {
    const Eigen::Matrix3d rotation =
        Eigen::AngleAxisd(20 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const int steps = static_cast<int>(seconds * kRateHz);
    for (int i = 0; i < steps; ++i) {
      const Eigen::Vector3d tip = from + (to - from) * (i + 0.5) / steps;
      Emit(rotation, tip - rotation * kTipInStylus);
    }
  }
  void LoseSight() { Emit(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), false); }

  std::vector<TimedPose> poses;

 private:
  void Emit(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation,
            bool visible = true) {
    std::normal_distribution<double> noise(0.0, 0.1);  // mm, per axis
    TimedPose pose;
    pose.transform.linear() = rotation;
    pose.transform.translation() =
        translation + Eigen::Vector3d(noise(random_), noise(random_), noise(random_));
    pose.status = visible ? PoseStatus::kOk : PoseStatus::kMissing;
    pose.timestamp_s = time_s_;
    time_s_ += 1.0 / kRateHz;
    poses.push_back(pose);
  }
  std::mt19937 random_;
  double time_s_ = 100.0;
};

TEST(LandmarkDetector, FindsEachPivotedDivotOnceWithinATenthOfAMillimetre) {
  const Eigen::Vector3d a(10, 20, -30), b(50, 20, -30), c(50, 60, -25), far(0, 0, 100);
  StylusSimulation sim(7);
  sim.Travel(far, a, 1.0);
  sim.Pivot(a, 2.5);  // landmark a
  sim.Travel(a, b, 1.0);
  sim.Pivot(b, 1.3);  // landmark b
  sim.Travel(b, c, 1.0);
  sim.Hold(c, 3.0);  // held still: the shaft does not sweep, no landmark
  sim.Travel(c, a, 1.0);
  sim.Pivot(a, 2.0);  // a again: too close to the first landmark
  sim.Travel(a, far, 1.0);

  LandmarkDetector detector(kTipInStylus);
  std::vector<Landmark> found;
  for (const TimedPose& pose : sim.poses) {
    if (auto landmark = detector.Add(pose)) found.push_back(*landmark);
  }
  ASSERT_EQ(found.size(), 2u);
  EXPECT_LT((found[0].position - a).norm(), 0.1) << found[0].position.transpose();
  EXPECT_LT((found[1].position - b).norm(), 0.1) << found[1].position.transpose();
  for (const Landmark& landmark : found) {
    EXPECT_GE(landmark.samples, 20);
    EXPECT_GE(landmark.shaft_sweep_mm, 30.0);
    EXPECT_LT(landmark.tip_rms_mm, 0.5);
  }
  EXPECT_EQ(detector.landmarks().size(), 2u);
}

TEST(LandmarkDetector, LosingSightRestartsTheStillPeriod) {
  const Eigen::Vector3d a(0, 0, 0);
  StylusSimulation sim(8);
  sim.Pivot(a, 0.8);
  sim.LoseSight();
  sim.Pivot(a, 0.8);  // 0.8 s + 0.8 s, but never 1 s in view without a break
  LandmarkDetector detector(kTipInStylus);
  int found = 0;
  for (const TimedPose& pose : sim.poses) found += detector.Add(pose).has_value();
  EXPECT_EQ(found, 0);

  sim.Pivot(a, 0.4);  // now 1.2 s since the loss
  for (std::size_t i = sim.poses.size() - 8; i < sim.poses.size(); ++i) {
    found += detector.Add(sim.poses[i]).has_value();
  }
  EXPECT_EQ(found, 1);
}

TEST(LandmarkDetector, AnUncalibratedTipThatWandersIsNotALandmark) {
  // The same motion seen through a tip offset 5 mm off: the "tip" circles instead of staying.
  const Eigen::Vector3d a(0, 0, 0);
  StylusSimulation sim(9);
  sim.Pivot(a, 3.0);
  LandmarkDetector detector(kTipInStylus + Eigen::Vector3d(5, 0, 0));
  int found = 0;
  for (const TimedPose& pose : sim.poses) found += detector.Add(pose).has_value();
  EXPECT_EQ(found, 0);
}

}  // namespace
}  // namespace ostnav::calibration
