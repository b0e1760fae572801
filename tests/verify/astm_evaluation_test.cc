// The ASTM F2554 plan and measurements on synthetic tracking with a known truth: exact tracking
// gives zero bias and precision; a registration offset moves every single point by it but no
// distance (distances need no registration); a tip calibration error shows up in the
// orientation measurement with the closed form of two opposite holds; Gaussian tracking noise
// gives the precision it was drawn with; unusable frames are skipped and named; a recording that
// does not match the plan is refused.
#include "verify/astm_evaluation.h"
#include "core/refused_input.h"
#include "core/rigid_transform.h"
#include "preop/accuracy_block.h"
#include "verify/astm_plan.h"
#include "verify/s1_plan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

namespace ostnav::verify {
namespace {

constexpr double kPi = 3.14159265358979323846;

const preop::AccuracyBlock& Block() {
  static const preop::AccuracyBlock block = preop::DesignAccuracyBlock(1);
  return block;
}

const AstmPlan& Plan() {
  static const AstmPlan plan = PlanAstmSession(Block(), PlanS1Session(Block()));
  return plan;
}

// The probe: tip 160 mm below the markers' origin, shaft along the stylus's z.
const Eigen::Vector3d kTip(0, 0, -160);
const Eigen::Vector3d kShaft = Eigen::Vector3d::UnitZ();

// The reference sits at the tracker's origin and the block (image) frame is the reference
// frame moved by this; so a hole's truth in the reference frame is kReferenceToImage^-1 * p.
Rigid3 ReferenceToImage() {
  return FromRotationVector(Eigen::Vector3d(0.1, -0.2, 0.3), Eigen::Vector3d(10, -20, 30));
}

// A dwell of `frames` frames with the tip exactly at `tip_in_reference`, the shaft along `shaft`,
// plus Gaussian noise of `sigma_mm` per axis on the stylus's position.
Capture Dwell(const Eigen::Vector3d& tip_in_reference, const Eigen::Vector3d& shaft,
              double roll_rad, int frames = 10, double sigma_mm = 0, std::mt19937* rng = nullptr) {
  Rigid3 stylus = Rigid3::Identity();
  stylus.linear() = Eigen::AngleAxisd(roll_rad, shaft.normalized()).matrix() *
                    Eigen::Quaterniond::FromTwoVectors(kShaft, shaft).matrix();
  stylus.translation() = tip_in_reference - stylus.linear() * kTip;
  Capture capture;
  std::normal_distribution<double> noise(0, sigma_mm);
  for (int i = 0; i < frames; ++i) {
    TrackedFrame f;
    f.reference_to_tracker.status = PoseStatus::kOk;
    f.stylus_to_tracker.status = PoseStatus::kOk;
    f.stylus_to_tracker.transform = stylus;
    if (sigma_mm > 0) {
      f.stylus_to_tracker.transform.translation() +=
          Eigen::Vector3d(noise(*rng), noise(*rng), noise(*rng));
    }
    capture.push_back(f);
  }
  return capture;
}

Eigen::Vector3d TruthInReference(int hole_id) {
  return ReferenceToImage().inverse(Eigen::Isometry) * HoleById(Block(), hole_id).position_mm;
}
Eigen::Vector3d AxisInReference(int hole_id) {
  return ReferenceToImage().linear().transpose() * HoleById(Block(), hole_id).axis;
}

// Every step of the plan with exact tracking (or noise), at every placement; orientation holds
// at the planned tilts, each rolled by `roll` (so a tip error turns with the hold).
AstmRecording Record(double sigma_mm = 0, unsigned seed = 1) {
  std::mt19937 rng(seed);
  AstmRecording recording;
  for (std::size_t p = 0; p < Plan().placements.size(); ++p) {
    AstmPlacementRecording r;
    for (int round = 0; round < Plan().point_rounds; ++round) {
      std::vector<Capture> touches;
      for (std::size_t i = 0; i < Plan().point_hole_ids.size(); ++i) {
        // Each touch rolled its own way, as a hand does.
        const int id = Plan().point_hole_ids[i];
        touches.push_back(Dwell(TruthInReference(id), AxisInReference(id), 0.3 * round + 0.7 * i,
                                10, sigma_mm, &rng));
      }
      r.rounds.push_back(touches);
    }
    const int rep = Plan().repeatability_hole_id;
    for (int t = 0; t < Plan().repeatability_touches; ++t) {
      r.repeatability.push_back(
          Dwell(TruthInReference(rep), AxisInReference(rep), 0.2 * t, 10, sigma_mm, &rng));
    }
    const int o = Plan().orientation_hole_id;
    const Eigen::Vector3d axis = AxisInReference(o);
    for (double tilt : Plan().orientation_tilts_deg) {
      const Eigen::Vector3d shaft =
          Eigen::AngleAxisd(tilt * kPi / 180, axis.unitOrthogonal()) * axis;
      r.orientation.push_back(Dwell(TruthInReference(o), shaft, 0, 10, sigma_mm, &rng));
    }
    recording.push_back(r);
  }
  return recording;
}

TEST(AstmPlan, SpreadsDistinctTaperHolesOverEveryRegionAvoidingTheFiducials) {
  const S1Plan s1 = PlanS1Session(Block());
  const AstmPlan& plan = Plan();
  ASSERT_EQ(plan.point_hole_ids.size(), 18u);
  std::set<int> ids(plan.point_hole_ids.begin(), plan.point_hole_ids.end());
  ids.insert(plan.repeatability_hole_id);
  ids.insert(plan.orientation_hole_id);
  EXPECT_EQ(ids.size(), 20u);
  std::set<int> regions;
  for (int id : ids) {
    const preop::BlockHole& hole = HoleById(Block(), id);
    EXPECT_EQ(hole.kind, preop::HoleKind::kTaper) << id;
    EXPECT_EQ(std::count(s1.fiducial_hole_ids.begin(), s1.fiducial_hole_ids.end(), id), 0) << id;
    regions.insert(hole.region);
  }
  EXPECT_EQ(regions.size(), 9u);
  EXPECT_EQ(plan.placements.size(), 3u);
}

TEST(AstmEvaluation, ExactTrackingHasNoBiasAndNoSpread) {
  const AstmEvaluation e =
      EvaluateAstm(Record(), Plan(), Block(), kTip, kShaft, ReferenceToImage());
  ASSERT_EQ(e.placements.size(), 3u);
  EXPECT_TRUE(e.warnings.empty());
  for (const BiasPrecision* b : {&e.total.single_point, &e.total.point_distance,
                                 &e.total.repeatability, &e.total.orientation}) {
    EXPECT_NEAR(b->bias_mm, 0, 1e-9);
    EXPECT_NEAR(b->precision_mm, 0, 1e-9);
    EXPECT_NEAR(b->max_mm, 0, 1e-9);
  }
  EXPECT_EQ(e.total.single_point.count, 3 * 18 * 3);
  EXPECT_EQ(e.total.point_distance.count, 3 * 3 * (18 * 17 / 2));
  EXPECT_EQ(e.total.repeatability.count, 3 * 10);
  EXPECT_EQ(e.total.orientation.count, 3 * 5);
  EXPECT_NEAR(e.total.orientation_max_tilt_deg, 40, 1e-6);
  ASSERT_EQ(e.total.orientation_bins.size(), 5u);
  EXPECT_EQ(e.total.orientation_bins[4].count, 3);
  EXPECT_DOUBLE_EQ(e.total.orientation_bins[4].from_deg, 35);
}

TEST(AstmEvaluation, ARegistrationOffsetMovesEveryPointButNoDistance) {
  // The system believes the block 0.8 mm away from where it is.
  Rigid3 wrong = ReferenceToImage();
  wrong.translation() += Eigen::Vector3d(0.8, 0, 0);
  const AstmEvaluation e = EvaluateAstm(Record(), Plan(), Block(), kTip, kShaft, wrong);
  EXPECT_NEAR(e.total.single_point.bias_mm, 0.8, 1e-9);
  EXPECT_NEAR(e.total.single_point.precision_mm, 0, 1e-9);
  EXPECT_NEAR(e.total.repeatability.bias_mm, 0.8, 1e-9);
  EXPECT_NEAR(e.total.point_distance.bias_mm, 0, 1e-9);
  EXPECT_NEAR(e.total.point_distance.max_mm, 0, 1e-9);
}

TEST(AstmEvaluation, ATipErrorTurnsWithThePointer) {
  // Two holds 180 degrees apart about the shaft with the calibrated tip 1 mm off sideways: the
  // measured tips are 1 mm either side of the truth, so the mean is right (bias 0) and the
  // standard deviation of the two is sqrt(2) mm.
  AstmPlan plan = Plan();
  plan.placements = {"one"};
  plan.orientation_tilts_deg = {0, 0};
  AstmRecording recording = Record();
  recording.resize(1);
  const int o = plan.orientation_hole_id;
  recording[0].orientation = {Dwell(TruthInReference(o), AxisInReference(o), 0),
                              Dwell(TruthInReference(o), AxisInReference(o), kPi)};
  const Eigen::Vector3d wrong_tip = kTip + Eigen::Vector3d(1, 0, 0);
  const AstmEvaluation e =
      EvaluateAstm(recording, plan, Block(), wrong_tip, kShaft, ReferenceToImage());
  EXPECT_NEAR(e.total.orientation.bias_mm, 0, 1e-9);
  EXPECT_NEAR(e.total.orientation.precision_mm, std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(e.total.orientation.max_mm, 1, 1e-9);
  // Every touch is rolled its own way: the distances see the tip error too (a constant offset
  // would cancel).
  EXPECT_GT(e.total.point_distance.precision_mm, 0.05);
}

TEST(AstmEvaluation, GaussianNoiseGivesThePrecisionItWasDrawnWith) {
  // 0.3 mm per axis on every frame, 10 frames a touch: a touch's mean has 0.3 / sqrt(10) per
  // axis, 3D standard deviation sqrt(3) * 0.3 / sqrt(10) = 0.164 mm.
  const AstmEvaluation e =
      EvaluateAstm(Record(0.3, 7), Plan(), Block(), kTip, kShaft, ReferenceToImage());
  const double expected = std::sqrt(3.0) * 0.3 / std::sqrt(10.0);
  // 324 degrees of freedom for single points: within 10 %.
  EXPECT_NEAR(e.total.single_point.precision_mm, expected, 0.1 * expected);
  // 27 for repeatability: within 30 %.
  EXPECT_NEAR(e.total.repeatability.precision_mm, expected, 0.3 * expected);
  // A point's bias is the length of a mean of 3 touches: about expected / sqrt(3) * 0.92.
  EXPECT_LT(e.total.single_point.bias_mm, expected);
  EXPECT_GT(e.total.single_point.bias_mm, 0.2 * expected);
  // Distances: the difference of two touches, per axis sqrt(2) * 0.3 / sqrt(10) along the line.
  EXPECT_NEAR(e.total.point_distance.precision_mm, std::sqrt(2.0) * 0.3 / std::sqrt(10.0),
              0.1 * 0.134);
  EXPECT_NEAR(e.total.point_distance.bias_mm, 0, 0.02);
}

TEST(AstmEvaluation, UnusableFramesAreSkippedAndATouchWithoutAnyIsNamed) {
  AstmRecording recording = Record();
  for (TrackedFrame& f : recording[1].rounds[2][4])
    f.stylus_to_tracker.status = PoseStatus::kMissing;
  recording[0].repeatability[0][3].reference_to_tracker.status = PoseStatus::kOutOfVolume;
  // A frame that is not OK has a wild pose: it must not count.
  recording[0].repeatability[0][3].stylus_to_tracker.transform.translation().x() += 50;
  const AstmEvaluation e =
      EvaluateAstm(recording, Plan(), Block(), kTip, kShaft, ReferenceToImage());
  ASSERT_EQ(e.warnings.size(), 1u);
  EXPECT_NE(e.warnings[0].find("near, left"), std::string::npos) << e.warnings[0];
  EXPECT_NE(e.warnings[0].find("round 3"), std::string::npos) << e.warnings[0];
  EXPECT_EQ(e.total.single_point.count, 3 * 18 * 3 - 1);
  EXPECT_NEAR(e.total.repeatability.max_mm, 0, 1e-9);
}

TEST(AstmEvaluation, ARecordingThatDoesNotMatchThePlanIsRefused) {
  AstmRecording recording = Record();
  recording.pop_back();
  EXPECT_THROW(EvaluateAstm(recording, Plan(), Block(), kTip, kShaft, ReferenceToImage()),
               RefusedInput);
  recording = Record();
  recording[2].rounds[1].pop_back();
  try {
    EvaluateAstm(recording, Plan(), Block(), kTip, kShaft, ReferenceToImage());
    FAIL() << "not refused";
  } catch (const RefusedInput& e) {
    EXPECT_NE(std::string(e.what()).find("round 2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ostnav::verify
