// HMD compensation B2 (seed system S1): property tests on random poses (seeded), and agreement
// with the same frame chain computed by the TransformRepository.
#include "calibration/hmd_compensation.h"

#include "core/rigid_transform.h"
#include "core/transform_repository.h"

#include <gtest/gtest.h>

#include <random>
#include <string>

namespace ostnav::calibration {
namespace {

Rigid3 RandomPose(std::mt19937& random, double translation_mm) {
  std::normal_distribution<double> normal(0, 1);
  std::uniform_real_distribution<double> angle(-3.1, 3.1);
  std::uniform_real_distribution<double> offset(-translation_mm, translation_mm);
  const Eigen::Vector3d axis = Eigen::Vector3d(normal(random), normal(random), normal(random));
  return FromRotationVector(angle(random) * axis.normalized(),
                            Eigen::Vector3d(offset(random), offset(random), offset(random)));
}

struct Scene {
  Rigid3 model_to_vcs_before;        // B1
  Rigid3 vcs_to_hmd;                 // R
  Rigid3 hmd_to_tracker_before;      // A1
  Rigid3 hmd_to_tracker_after;       // A2
  Rigid3 patient_to_tracker_before;  // A3
  Rigid3 patient_to_tracker_after;   // A4
};

Scene RandomScene(std::mt19937& random) {
  return {RandomPose(random, 300),  RandomPose(random, 100),  RandomPose(random, 1500),
          RandomPose(random, 1500), RandomPose(random, 1500), RandomPose(random, 1500)};
}

Rigid3 B2(const Scene& s) {
  return ModelToVcsAfterMotion(s.model_to_vcs_before, s.vcs_to_hmd, s.hmd_to_tracker_before,
                               s.hmd_to_tracker_after, s.patient_to_tracker_before,
                               s.patient_to_tracker_after);
}

// 200 random scenes, 20 model points each (coordinates up to 200 mm): the model points keep
// their patient-frame (frame 2) coordinates, A4^-1 A2 R B2 X == A3^-1 A1 R B1 X, to 1e-9 mm.
TEST(HmdCompensation, ModelPointsKeepTheirPatientCoordinates) {
  std::mt19937 random(2024);
  std::uniform_real_distribution<double> coordinate(-200, 200);
  for (int trial = 0; trial < 200; ++trial) {
    const Scene s = RandomScene(random);
    const Rigid3 b2 = B2(s);
    for (int point = 0; point < 20; ++point) {
      const Eigen::Vector3d x(coordinate(random), coordinate(random), coordinate(random));
      const Eigen::Vector3d before = s.patient_to_tracker_before.inverse(Eigen::Isometry) *
                                     s.hmd_to_tracker_before * s.vcs_to_hmd *
                                     s.model_to_vcs_before * x;
      const Eigen::Vector3d after = s.patient_to_tracker_after.inverse(Eigen::Isometry) *
                                    s.hmd_to_tracker_after * s.vcs_to_hmd * b2 * x;
      ASSERT_LT((after - before).norm(), 1e-9) << "trial " << trial << " point " << point;
    }
  }
}

TEST(HmdCompensation, NoMotionLeavesTheModelMatrixUnchanged) {
  std::mt19937 random(7);
  Scene s = RandomScene(random);
  s.hmd_to_tracker_after = s.hmd_to_tracker_before;
  s.patient_to_tracker_after = s.patient_to_tracker_before;
  EXPECT_LT((B2(s).matrix() - s.model_to_vcs_before.matrix()).norm(), 1e-9);
}

// Head and patient moving together (a rigid motion of both in the tracker frame) changes nothing
// in the display.
TEST(HmdCompensation, MovingHeadAndPatientTogetherLeavesTheModelMatrixUnchanged) {
  std::mt19937 random(8);
  Scene s = RandomScene(random);
  const Rigid3 motion = RandomPose(random, 500);
  s.hmd_to_tracker_after = motion * s.hmd_to_tracker_before;
  s.patient_to_tracker_after = motion * s.patient_to_tracker_before;
  EXPECT_LT((B2(s).matrix() - s.model_to_vcs_before.matrix()).norm(), 1e-9);
}

// The same chain through the TransformRepository (static calibrations, live tracker poses):
// ModelToPatient from the "before" poses, then ModelToVcs from the "after" poses, equals B2.
TEST(HmdCompensation, EqualsTheFrameChainOfTheTransformRepository) {
  std::mt19937 random(99);
  for (int trial = 0; trial < 20; ++trial) {
    const Scene s = RandomScene(random);

    TransformRepository before;
    before.SetStatic("ModelToVcs", s.model_to_vcs_before);
    before.SetStatic("VcsToHmd", s.vcs_to_hmd);
    before.DeclareLive("HmdToTracker", 0.1);
    before.DeclareLive("PatientToTracker", 0.1);
    before.UpdateLive("HmdToTracker", {s.hmd_to_tracker_before, PoseStatus::kOk, 10.0, {}});
    before.UpdateLive("PatientToTracker", {s.patient_to_tracker_before, PoseStatus::kOk, 10.0, {}});
    const TransformResult model_to_patient = before.Get("Model", "Patient", 10.0);
    ASSERT_TRUE(model_to_patient.ok()) << model_to_patient.reason;
    EXPECT_LT((model_to_patient.pose.transform.matrix() -
               ModelToPatient(s.model_to_vcs_before, s.vcs_to_hmd, s.hmd_to_tracker_before,
                              s.patient_to_tracker_before)
                   .matrix())
                  .norm(),
              1e-9);

    TransformRepository after;
    after.SetStatic("ModelToPatient", model_to_patient.pose.transform);
    after.SetStatic("VcsToHmd", s.vcs_to_hmd);
    after.DeclareLive("HmdToTracker", 0.1);
    after.DeclareLive("PatientToTracker", 0.1);
    after.UpdateLive("HmdToTracker", {s.hmd_to_tracker_after, PoseStatus::kOk, 20.0, {}});
    after.UpdateLive("PatientToTracker", {s.patient_to_tracker_after, PoseStatus::kOk, 20.0, {}});
    const TransformResult model_to_vcs = after.Get("Model", "Vcs", 20.0);
    ASSERT_TRUE(model_to_vcs.ok()) << model_to_vcs.reason;
    EXPECT_LT((model_to_vcs.pose.transform.matrix() - B2(s).matrix()).norm(), 1e-9);
  }
}

TEST(HmdCompensation, PerFrameFormEqualsTheOneShotFormula) {
  std::mt19937 random(5);
  const Scene s = RandomScene(random);
  const Rigid3 model_to_patient = ModelToPatient(
      s.model_to_vcs_before, s.vcs_to_hmd, s.hmd_to_tracker_before, s.patient_to_tracker_before);
  const TimedPose now =
      ModelToVcs(model_to_patient, s.vcs_to_hmd, {s.hmd_to_tracker_after, PoseStatus::kOk, 3.5, {}},
                 {s.patient_to_tracker_after, PoseStatus::kOk, 3.25, {}});
  EXPECT_TRUE(now.ok());
  EXPECT_EQ(now.timestamp_s, 3.25);  // as fresh as the older part
  EXPECT_LT((now.transform.matrix() - B2(s).matrix()).norm(), 1e-9);
}

TEST(HmdCompensation, PerFrameFormIsNotOkWhenAPoseIsNot) {
  std::mt19937 random(6);
  const Scene s = RandomScene(random);
  const TimedPose now = ModelToVcs(Rigid3::Identity(), s.vcs_to_hmd,
                                   {s.hmd_to_tracker_after, PoseStatus::kOk, 1.0, {}},
                                   {s.patient_to_tracker_after, PoseStatus::kMissing, 1.0, {}});
  EXPECT_EQ(now.status, PoseStatus::kMissing);
  EXPECT_TRUE(now.transform.matrix().isIdentity());
}

TEST(HmdCompensation, RefusesANonRigidTransformAndNamesIt) {
  std::mt19937 random(9);
  Scene s = RandomScene(random);
  s.patient_to_tracker_after.linear() *= 1.05;
  try {
    B2(s);
    FAIL() << "a scaled PatientToTracker was accepted";
  } catch (const GeometryError& error) {
    EXPECT_NE(std::string(error.what()).find("PatientToTracker after (A4)"), std::string::npos)
        << error.what();
  }
}

}  // namespace
}  // namespace ostnav::calibration
