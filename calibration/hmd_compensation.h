#pragma once
// HMD compensation (seed system S1, the transform B2): keeps the virtual model fixed to the
// patient while both the head (HMD) and the patient move.
//
// Frames: Model (the model's own coordinates), Vcs (the display's virtual coordinate system),
// Hmd (reference frame 1, on the HMD), Patient (reference frame 2, on the patient), Tracker.
// The paper's symbols, with the names used here:
//   B1 = ModelToVcs before the motion (identity in practice)     model_to_vcs_before
//   B2 = ModelToVcs after the motion (the result)                model_to_vcs_after
//   R  = VcsToHmd, the display registration                      vcs_to_hmd
//   A1 = HmdToTracker before,  A2 = HmdToTracker after           hmd_to_tracker_before/after
//   A3 = PatientToTracker before, A4 = PatientToTracker after    patient_to_tracker_before/after
// The paper's prose calls R the registration "from the VCS to frame 2", but its equations apply
// A1 (frame 1 to tracker) to R * B1 * X, so R must land in frame 1, the HMD frame; with R as
// VcsToHmd every product below reads right to left from frame to frame.
//
// A model point must keep its patient-frame coordinates:
//   model_to_patient = inverse(A3) * A1 * R * B1 = inverse(A4) * A2 * R * B2,
// hence B2 = inverse(inverse(A4) * A2 * R) * inverse(A3) * A1 * R * B1.
// The server does the same in two steps: ModelToPatient once when the model is placed, then
// ModelToVcs for every frame from the live HMD and patient poses.

#include "core/timed_pose.h"

namespace ostnav::calibration {

// The paper's one-shot formula for B2. Throws GeometryError naming the transform that is not
// finite and rigid.
Rigid3 ModelToVcsAfterMotion(const Rigid3& model_to_vcs_before, const Rigid3& vcs_to_hmd,
                             const Rigid3& hmd_to_tracker_before,
                             const Rigid3& hmd_to_tracker_after,
                             const Rigid3& patient_to_tracker_before,
                             const Rigid3& patient_to_tracker_after);

// The model's pose in the patient frame when it was placed: inverse(A3) * A1 * R * B1.
Rigid3 ModelToPatient(const Rigid3& model_to_vcs, const Rigid3& vcs_to_hmd,
                      const Rigid3& hmd_to_tracker, const Rigid3& patient_to_tracker);

// Per frame: ModelToVcs = inverse(R) * inverse(HmdToTracker) * PatientToTracker * ModelToPatient.
// OK only if both live poses are OK (core/pose_status.h CombineStatus); the timestamp is the older
// of the two, since the result is only as fresh as its stalest part. The transform is computed
// only when both poses are OK; otherwise it is the identity and must not be drawn.
TimedPose ModelToVcs(const Rigid3& model_to_patient, const Rigid3& vcs_to_hmd,
                     const TimedPose& hmd_to_tracker, const TimedPose& patient_to_tracker);

}  // namespace ostnav::calibration
