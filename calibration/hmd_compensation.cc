#include "calibration/hmd_compensation.h"

#include <algorithm>
#include <string>

namespace ostnav::calibration {
namespace {

// A rigid transform from outside must be finite and have a rotation part.
void CheckRigid(const Rigid3& transform, const char* name) {
  if (!transform.matrix().allFinite()) {
    throw GeometryError(std::string("HMD compensation: ") + name +
                        " has a number that is not finite");
  }
  if (std::string problem = RotationProblem(transform.linear()); !problem.empty()) {
    throw GeometryError(std::string("HMD compensation: ") + name + ": " + problem);
  }
}

}  // namespace

Rigid3 ModelToVcsAfterMotion(const Rigid3& model_to_vcs_before, const Rigid3& vcs_to_hmd,
                             const Rigid3& hmd_to_tracker_before,
                             const Rigid3& hmd_to_tracker_after,
                             const Rigid3& patient_to_tracker_before,
                             const Rigid3& patient_to_tracker_after) {
  CheckRigid(hmd_to_tracker_after, "HmdToTracker after (A2)");
  CheckRigid(patient_to_tracker_after, "PatientToTracker after (A4)");
  const Rigid3 model_to_patient = ModelToPatient(model_to_vcs_before, vcs_to_hmd,
                                                 hmd_to_tracker_before, patient_to_tracker_before);
  // B2 = (A4^-1 A2 R)^-1 * (A3^-1 A1 R B1)
  const Rigid3 vcs_to_patient_after =
      patient_to_tracker_after.inverse(Eigen::Isometry) * hmd_to_tracker_after * vcs_to_hmd;
  return vcs_to_patient_after.inverse(Eigen::Isometry) * model_to_patient;
}

Rigid3 ModelToPatient(const Rigid3& model_to_vcs, const Rigid3& vcs_to_hmd,
                      const Rigid3& hmd_to_tracker, const Rigid3& patient_to_tracker) {
  CheckRigid(model_to_vcs, "ModelToVcs (B1)");
  CheckRigid(vcs_to_hmd, "VcsToHmd (R)");
  CheckRigid(hmd_to_tracker, "HmdToTracker (A1)");
  CheckRigid(patient_to_tracker, "PatientToTracker (A3)");
  return patient_to_tracker.inverse(Eigen::Isometry) * hmd_to_tracker * vcs_to_hmd * model_to_vcs;
}

TimedPose ModelToVcs(const Rigid3& model_to_patient, const Rigid3& vcs_to_hmd,
                     const TimedPose& hmd_to_tracker, const TimedPose& patient_to_tracker) {
  TimedPose out;
  out.status = CombineStatus(hmd_to_tracker.status, patient_to_tracker.status);
  out.timestamp_s = std::min(hmd_to_tracker.timestamp_s, patient_to_tracker.timestamp_s);
  if (!out.ok()) return out;
  CheckRigid(model_to_patient, "ModelToPatient");
  CheckRigid(vcs_to_hmd, "VcsToHmd (R)");
  CheckRigid(hmd_to_tracker.transform, "HmdToTracker");
  CheckRigid(patient_to_tracker.transform, "PatientToTracker");
  out.transform = vcs_to_hmd.inverse(Eigen::Isometry) *
                  hmd_to_tracker.transform.inverse(Eigen::Isometry) * patient_to_tracker.transform *
                  model_to_patient;
  return out;
}

}  // namespace ostnav::calibration
