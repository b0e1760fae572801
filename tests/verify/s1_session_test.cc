// The S1 session's plan and its evaluation on exact (noise-free) tracking: the plan's holes and
// surface samples against the block's design and mesh, and the evaluation against the truth it
// was built from (errors at the level of the coarse mesh only), including a tip error injected
// on purpose, which the distance errors must show.
#include "core/refused_input.h"
#include "core/rigid_transform.h"
#include "preop/accuracy_block.h"
#include "registration/closest_point.h"
#include "verify/s1_evaluation.h"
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
const registration::ClosestPointTree& Surface() {
  static const registration::ClosestPointTree tree(preop::AccuracyBlockMesh(Block(), 1.0));
  return tree;
}

TEST(S1Plan, UsesDistinctHolesOfTheRightKindsSpreadOverEveryRegion) {
  const S1Plan plan = PlanS1Session(Block());
  ASSERT_EQ(plan.fiducial_hole_ids.size(), 6u);
  ASSERT_EQ(plan.target_hole_ids.size(), 100u);
  ASSERT_EQ(plan.axis_hole_ids.size(), 30u);
  std::set<int> all(plan.fiducial_hole_ids.begin(), plan.fiducial_hole_ids.end());
  all.insert(plan.target_hole_ids.begin(), plan.target_hole_ids.end());
  all.insert(plan.axis_hole_ids.begin(), plan.axis_hole_ids.end());
  EXPECT_EQ(all.size(), 136u);  // no hole twice
  std::set<int> target_regions, axis_regions, fiducial_heights;
  for (int id : plan.fiducial_hole_ids) {
    EXPECT_EQ(HoleById(Block(), id).kind, preop::HoleKind::kTaper);
    fiducial_heights.insert(static_cast<int>(HoleById(Block(), id).position_mm.z()));
  }
  for (int id : plan.target_hole_ids) {
    EXPECT_EQ(HoleById(Block(), id).kind, preop::HoleKind::kTaper);
    target_regions.insert(HoleById(Block(), id).region);
  }
  for (int id : plan.axis_hole_ids) {
    EXPECT_EQ(HoleById(Block(), id).kind, preop::HoleKind::kThrough);
    axis_regions.insert(HoleById(Block(), id).region);
  }
  EXPECT_EQ(target_regions.size(), 9u);
  EXPECT_EQ(axis_regions.size(), 8u);      // region 5 has no through hole
  EXPECT_GE(fiducial_heights.size(), 3u);  // not coplanar
  EXPECT_THROW(HoleById(Block(), 999), std::out_of_range);
}

TEST(S1Plan, SurfaceSamplesLieOnTheBlockMeshWithItsNormals) {
  const std::vector<SurfaceSample> samples = BlockSurfaceSamples(Block(), 400, 7);
  ASSERT_EQ(samples.size(), 400u);
  int walls = 0;
  for (const SurfaceSample& s : samples) {
    const registration::SurfacePoint closest = Surface().Closest(s.point_mm);
    // Flat faces of a 1 mm flying-edges mesh: within a tenth of the voxel.
    EXPECT_LT(closest.distance_mm, 0.1) << s.point_mm.transpose();
    EXPECT_GT(closest.normal.dot(s.normal), 0.99) << s.point_mm.transpose();
    if (s.normal.z() < 0.5) ++walls;
  }
  EXPECT_EQ(walls, 160);  // 40 %
  // Seeded: the same seed gives the same points.
  EXPECT_EQ(BlockSurfaceSamples(Block(), 5, 7)[3].point_mm, samples[3].point_mm);
}

// A noise-free session: the reference beside the block, the stylus placed exactly.
const Eigen::Vector3d kTip(12.5, -4.0, -158.0);
const Eigen::Vector3d kShaft = Eigen::Vector3d(-4.5, 12.0, 158.0).normalized();

struct ExactSession {
  Rigid3 block_to_tracker =
      FromRotationVector(Eigen::Vector3d(-0.4, 0.1, 0.2), Eigen::Vector3d(10, 20, -950));
  Rigid3 reference_to_tracker =
      block_to_tracker *
      FromRotationVector(Eigen::Vector3d(0, -kPi / 2, 0), Eigen::Vector3d(280, 75, 40));
  std::mt19937_64 random{3};

  TrackedFrame Frame(const Rigid3& stylus_to_tracker) const {
    TrackedFrame f;
    f.stylus_to_tracker.transform = stylus_to_tracker;
    f.stylus_to_tracker.status = PoseStatus::kOk;
    f.reference_to_tracker.transform = reference_to_tracker;
    f.reference_to_tracker.status = PoseStatus::kOk;
    return f;
  }
  // Tip at `tip_in_block`, shaft along `shaft_in_block`, turned by `roll` about it.
  Rigid3 Stylus(const Eigen::Vector3d& tip_in_block, const Eigen::Vector3d& shaft_in_block,
                double roll) const {
    const Eigen::Vector3d shaft = block_to_tracker.linear() * shaft_in_block.normalized();
    Rigid3 pose = Rigid3::Identity();
    pose.linear() = Eigen::AngleAxisd(roll, shaft).matrix() *
                    Eigen::Quaterniond::FromTwoVectors(kShaft, shaft).matrix();
    pose.translation() = block_to_tracker * tip_in_block - pose.linear() * kTip;
    return pose;
  }
  Capture Dwell(const Eigen::Vector3d& tip_in_block, const Eigen::Vector3d& shaft_in_block) {
    std::uniform_real_distribution<double> roll(-kPi / 2, kPi / 2);
    return {Frame(Stylus(tip_in_block, shaft_in_block, roll(random)))};
  }

  S1Recording Record(const S1Plan& plan) {
    S1Recording r;
    const Eigen::Vector3d divot(90, 175, 30);
    for (int i = 0; i < 40; ++i) {  // a 25 degree cone, turning
      const double a = 2 * kPi * i / 40;
      const Eigen::Vector3d shaft(std::sin(0.44) * std::cos(a), std::sin(0.44) * std::sin(a),
                                  std::cos(0.44));
      r.pivot.push_back(Frame(Stylus(divot, shaft, 0.5 * std::sin(a))));
      r.spin.push_back(Frame(Stylus(divot, Eigen::Vector3d::UnitZ(), -1.5 + 3.0 * i / 39)));
    }
    for (int id : plan.fiducial_hole_ids) {
      r.fiducials.push_back(Dwell(HoleById(Block(), id).position_mm, {0.1, 0.2, 1}));
    }
    for (const SurfaceSample& s : BlockSurfaceSamples(Block(), 300, 5)) {
      r.surface.push_back(Dwell(s.point_mm, s.normal + Eigen::Vector3d(0, 0, 1.2)).front());
    }
    for (int id : plan.target_hole_ids) {
      r.targets.push_back(Dwell(HoleById(Block(), id).position_mm, {-0.2, 0.1, 1}));
    }
    for (int id : plan.axis_hole_ids) {
      const preop::BlockHole& hole = HoleById(Block(), id);
      r.axis_holes.push_back(Dwell(hole.position_mm - 5 * hole.axis, hole.axis));
    }
    return r;
  }
};

TEST(S1Evaluation, ExactTrackingGivesErrorsAtTheMeshLevel) {
  const S1Plan plan = PlanS1Session(Block());
  ExactSession session;
  const S1Evaluation e = EvaluateS1(session.Record(plan), plan, Block(), Surface());
  EXPECT_TRUE(e.warnings.empty()) << e.warnings.front();
  EXPECT_LT((e.tip_in_stylus_mm - kTip).norm(), 1e-6);
  EXPECT_GT(e.shaft_in_stylus.dot(kShaft), std::cos(1e-6));
  EXPECT_TRUE(e.registration.accepted) << e.registration.message;
  ASSERT_EQ(e.holes.size(), 130u);
  const AccuracyTable table = Tabulate(e.holes);
  EXPECT_EQ(table.total.distance_mm.count, 100);
  EXPECT_EQ(table.total.angle_deg.count, 30);
  // Only the mesh (1 mm voxels, flat faces within a tenth of a voxel) separates the surface
  // registration from the truth.
  EXPECT_LT(table.total.distance_mm.max, 0.05);
  EXPECT_LT(table.total.angle_deg.max, 0.02);
}

TEST(S1Evaluation, AnInjectedTipErrorShowsInTheDistanceErrors) {
  const S1Plan plan = PlanS1Session(Block());
  ExactSession session;
  S1Options options;
  options.injected_tip_error_mm = {2, 0, 0};
  const S1Evaluation e = EvaluateS1(session.Record(plan), plan, Block(), Surface(), options);
  const AccuracyTable table = Tabulate(e.holes);
  // The stylus turns +-90 degrees about its shaft between touches, so the registration cannot
  // absorb a sideways tip error: most of the 2 mm remains.
  EXPECT_GT(table.total.distance_mm.mean, 1.0);
  // With the true registration, every target is off by the full 2 mm.
  options.true_reference_to_image =
      session.block_to_tracker.inverse(Eigen::Isometry) * session.reference_to_tracker;
  const AccuracyTable with_truth =
      Tabulate(EvaluateS1(session.Record(plan), plan, Block(), Surface(), options).holes);
  EXPECT_NEAR(with_truth.total.distance_mm.mean, 2.0, 1e-6);
}

TEST(S1Evaluation, UnusableFramesAreNotMeasurementsAndMismatchedRecordingsAreRefused) {
  const S1Plan plan = PlanS1Session(Block());
  ExactSession session;
  S1Recording recording = session.Record(plan);
  recording.targets[3].front().reference_to_tracker.status = PoseStatus::kMissing;
  const S1Evaluation e = EvaluateS1(recording, plan, Block(), Surface());
  EXPECT_TRUE(std::isnan(e.holes[3].distance_error_mm));
  ASSERT_EQ(e.warnings.size(), 1u);
  EXPECT_NE(e.warnings[0].find("was not seen"), std::string::npos);
  EXPECT_EQ(Tabulate(e.holes).total.distance_mm.count, 99);

  recording.axis_holes.pop_back();
  EXPECT_THROW(EvaluateS1(recording, plan, Block(), Surface()), RefusedInput);
  recording = session.Record(plan);
  recording.pivot.resize(3);
  try {
    EvaluateS1(recording, plan, Block(), Surface());
    FAIL() << "a 3-pose pivot was accepted";
  } catch (const RefusedInput& refused) {
    EXPECT_NE(std::string(refused.what()).find("pivot calibration"), std::string::npos);
  }
}

}  // namespace
}  // namespace ostnav::verify
