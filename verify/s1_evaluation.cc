#include "verify/s1_evaluation.h"

#include "core/refused_input.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace ostnav::verify {
namespace {

// Concatenates with += (GCC 12 -O3 warns falsely on "x" + std::string chains).
template <typename... Parts>
std::string Join(const Parts&... parts) {
  std::string text;
  ((text += parts), ...);
  return text;
}

std::vector<TimedPose> StylusToReferencePoses(const Capture& capture) {
  std::vector<TimedPose> poses;
  poses.reserve(capture.size());
  for (const TrackedFrame& frame : capture) poses.push_back(StylusToReference(frame));
  return poses;
}

// The mean tip position (reference frame) over a dwell's usable frames; nullopt if none.
std::optional<Eigen::Vector3d> MeanTip(const Capture& dwell, const Eigen::Vector3d& tip_in_stylus) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (const TrackedFrame& frame : dwell) {
    const TimedPose pose = StylusToReference(frame);
    if (!pose.ok()) continue;
    sum += pose.transform * tip_in_stylus;
    ++n;
  }
  if (n == 0) return std::nullopt;
  return sum / n;
}

// The mean shaft direction (reference frame, unit) over a dwell's usable frames.
std::optional<Eigen::Vector3d> MeanShaft(const Capture& dwell, const Eigen::Vector3d& shaft) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const TrackedFrame& frame : dwell) {
    const TimedPose pose = StylusToReference(frame);
    if (pose.ok()) sum += pose.transform.linear() * shaft;
  }
  if (sum.norm() == 0) return std::nullopt;
  return sum.normalized();
}

// Runs one step, naming it in a refusal.
template <typename Step>
auto Named(const char* step, Step&& run) {
  try {
    return run();
  } catch (const RefusedInput& e) {
    std::string message = step;
    message += ": ";
    message += e.what();
    throw RefusedInput(message);
  }
}

void CheckCount(const char* what, std::size_t recorded, std::size_t planned) {
  if (recorded == planned) return;
  std::string message = "the recording has ";
  message += std::to_string(recorded);
  message += ' ';
  message += what;
  message += " dwells but the plan has ";
  message += std::to_string(planned);
  throw RefusedInput(message);
}

}  // namespace

TimedPose StylusToReference(const TrackedFrame& frame) {
  TimedPose pose;
  pose.timestamp_s = frame.stylus_to_tracker.timestamp_s;
  if (!frame.stylus_to_tracker.ok() || !frame.reference_to_tracker.ok()) {
    pose.status = frame.stylus_to_tracker.ok() ? frame.reference_to_tracker.status
                                               : frame.stylus_to_tracker.status;
    return pose;
  }
  pose.status = PoseStatus::kOk;
  pose.transform = frame.reference_to_tracker.transform.inverse(Eigen::Isometry) *
                   frame.stylus_to_tracker.transform;
  return pose;
}

S1Evaluation EvaluateS1(const S1Recording& recording, const S1Plan& plan,
                        const preop::AccuracyBlock& block,
                        const registration::ClosestPointTree& block_surface,
                        const S1Options& options) {
  CheckCount("fiducial", recording.fiducials.size(), plan.fiducial_hole_ids.size());
  CheckCount("target hole", recording.targets.size(), plan.target_hole_ids.size());
  CheckCount("through hole", recording.axis_holes.size(), plan.axis_hole_ids.size());
  S1Evaluation e;

  // 1. The probe: pivot (tip), then axis (shaft), as the technician calibrates it.
  e.pivot = Named("pivot calibration", [&] {
    return calibration::CalibratePivot(StylusToReferencePoses(recording.pivot), options.pivot);
  });
  if (!e.pivot.confident())
    e.warnings.push_back(Join("pivot calibration is poor: ", e.pivot.quality_reason));
  e.tip_in_stylus_mm = options.true_tip_in_stylus_mm.value_or(e.pivot.tip_in_tool_mm) +
                       options.injected_tip_error_mm;
  e.axis = Named("axis calibration", [&] {
    return calibration::CalibrateAxis(StylusToReferencePoses(recording.spin), options.axis);
  });
  e.shaft_in_stylus = options.true_shaft_in_stylus.value_or(Named("axis calibration", [&] {
    return calibration::ShaftTowardsMarkers(e.axis.shaft_in_tool, e.tip_in_stylus_mm);
  }));

  // 2. Registration: the fiducial holes touched (reference frame) against their planned
  // positions (image frame), refined on the surface points.
  std::vector<Eigen::Vector3d> fiducials_in_reference, fiducials_in_image, surface_in_reference;
  for (std::size_t i = 0; i < plan.fiducial_hole_ids.size(); ++i) {
    const std::optional<Eigen::Vector3d> tip = MeanTip(recording.fiducials[i], e.tip_in_stylus_mm);
    if (!tip) {
      e.warnings.push_back(Join("fiducial hole ", std::to_string(plan.fiducial_hole_ids[i]),
                                " was not seen: left out of the registration"));
      continue;
    }
    fiducials_in_reference.push_back(*tip);
    fiducials_in_image.push_back(HoleById(block, plan.fiducial_hole_ids[i]).position_mm);
  }
  for (const TrackedFrame& frame : recording.surface) {
    const TimedPose pose = StylusToReference(frame);
    if (pose.ok()) surface_in_reference.push_back(pose.transform * e.tip_in_stylus_mm);
  }
  e.registration = Named("registration", [&] {
    return registration::RegisterFiducialsAndSurface(fiducials_in_reference, fiducials_in_image,
                                                     surface_in_reference, block_surface,
                                                     options.registration);
  });
  if (!e.registration.accepted)
    e.warnings.push_back(Join("registration: ", e.registration.message));
  e.reference_to_image = options.true_reference_to_image.value_or(e.registration.moving_to_fixed);

  // 3. The measurements.
  const auto measurement = [&](int id) {
    const preop::BlockHole& hole = HoleById(block, id);
    HoleMeasurement m;
    m.hole_id = id;
    m.region = hole.region;
    m.x_mm = hole.position_mm.x();
    m.y_mm = hole.position_mm.y();
    m.z_mm = hole.position_mm.z();
    return m;
  };
  for (std::size_t i = 0; i < plan.target_hole_ids.size(); ++i) {
    HoleMeasurement m = measurement(plan.target_hole_ids[i]);
    const std::optional<Eigen::Vector3d> tip = MeanTip(recording.targets[i], e.tip_in_stylus_mm);
    if (tip) {
      m.distance_error_mm =
          (e.reference_to_image * *tip - HoleById(block, m.hole_id).position_mm).norm();
    } else {
      e.warnings.push_back(Join("target hole ", std::to_string(m.hole_id), " was not seen"));
    }
    e.holes.push_back(m);
  }
  for (std::size_t i = 0; i < plan.axis_hole_ids.size(); ++i) {
    HoleMeasurement m = measurement(plan.axis_hole_ids[i]);
    const std::optional<Eigen::Vector3d> shaft =
        MeanShaft(recording.axis_holes[i], e.shaft_in_stylus);
    if (shaft) {
      const Eigen::Vector3d in_image = e.reference_to_image.linear() * *shaft;
      const double cosine = std::clamp(in_image.dot(HoleById(block, m.hole_id).axis), -1.0, 1.0);
      m.angle_error_deg = DegreesFromRadians(std::acos(cosine));
    } else {
      e.warnings.push_back(Join("through hole ", std::to_string(m.hole_id), " was not seen"));
    }
    e.holes.push_back(m);
  }
  return e;
}

}  // namespace ostnav::verify
