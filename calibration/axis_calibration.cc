#include "calibration/axis_calibration.h"

#include "calibration/usable_poses.h"

#include "core/refused_input.h"
#include "core/rigid_transform.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ostnav::calibration {
namespace {

std::string Deg(double value) {
  return FormatShortest(std::round(value * 100) / 100) + " deg";
}

// Any unit vector perpendicular to `v` (unit).
Eigen::Vector3d AnyPerpendicular(const Eigen::Vector3d& v) {
  const Eigen::Vector3d other =
      std::abs(v.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return v.cross(other).normalized();
}

// The tip frame from its origin and its Z axis (unit, tool frame), with PLUS's X rule.
Rigid3 TipFrame(const Eigen::Vector3d& tip_in_tool_mm, const Eigen::Vector3d& z_in_tool) {
  const double cos_20 = std::cos(RadiansFromDegrees(20.0));
  const Eigen::Vector3d reference_x = std::abs(z_in_tool.dot(Eigen::Vector3d::UnitX())) > cos_20
                                          ? Eigen::Vector3d::UnitY()
                                          : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d x = (reference_x - reference_x.dot(z_in_tool) * z_in_tool).normalized();
  Rigid3 tip_to_tool = Rigid3::Identity();
  tip_to_tool.linear().col(0) = x;
  tip_to_tool.linear().col(1) = z_in_tool.cross(x);
  tip_to_tool.linear().col(2) = z_in_tool;
  tip_to_tool.translation() = tip_in_tool_mm;
  return tip_to_tool;
}

void CheckTip(const Eigen::Vector3d& tip_in_tool_mm) {
  if (!tip_in_tool_mm.allFinite()) throw RefusedInput("tip frame: the tip is not finite");
  if (tip_in_tool_mm.norm() < 1.0) {
    throw RefusedInput(
        "tip frame: the tip is within 1 mm of the tool origin, so the direction "
        "from the tip to the markers is undefined");
  }
}

}  // namespace

AxisResult CalibrateAxis(const std::vector<TimedPose>& stylus_to_reference,
                         const AxisOptions& options) {
  if (options.min_usable_poses < 3 || !(options.min_spin_deg >= 0) ||
      !(options.max_wobble_rms_deg > 0)) {
    throw std::invalid_argument(
        "AxisOptions: min_usable_poses must be >= 3, min_spin_deg >= 0, max_wobble_rms_deg > 0");
  }
  AxisResult result;
  const UsablePoses usable = SelectUsablePoses(stylus_to_reference, "axis calibration");
  result.skipped_count = usable.skipped_count;
  result.pose_index = usable.input_index;
  std::vector<Eigen::Matrix3d> rotations;
  for (const Rigid3& pose : usable.poses) rotations.push_back(pose.linear());
  result.usable_count = static_cast<int>(rotations.size());
  if (result.usable_count < options.min_usable_poses) {
    throw RefusedInput("axis calibration: " + std::to_string(result.usable_count) +
                       " usable (OK) poses of " + std::to_string(stylus_to_reference.size()) +
                       ", fewer than the " + std::to_string(options.min_usable_poses) + " needed");
  }

  // a = top right singular vector of the mean rotation; b = M a / |M a|.
  Eigen::Matrix3d mean = Eigen::Matrix3d::Zero();
  for (const Eigen::Matrix3d& r : rotations) mean += r;
  mean /= static_cast<double>(rotations.size());
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(mean, Eigen::ComputeFullV);
  const Eigen::Vector3d a = svd.matrixV().col(0).normalized();
  const Eigen::Vector3d b = (mean * a).normalized();
  result.shaft_in_tool = a;
  result.shaft_in_reference = b;

  // Spin: the angle of a tool-frame direction u perpendicular to the shaft, seen about b,
  // unwrapped along the poses in input order.
  const Eigen::Vector3d u = AnyPerpendicular(a);
  double sum_sq = 0, angle = 0, min_angle = 0, max_angle = 0;
  Eigen::Vector3d previous = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < rotations.size(); ++k) {
    const Eigen::Vector3d axis_now = rotations[k] * a;
    const double wobble = std::atan2(axis_now.cross(b).norm(), axis_now.dot(b));
    result.wobble_deg.push_back(DegreesFromRadians(wobble));
    sum_sq += wobble * wobble;

    Eigen::Vector3d w = rotations[k] * u;
    w -= w.dot(b) * b;
    if (k > 0) {
      angle += std::atan2(previous.cross(w).dot(b), previous.dot(w));
      min_angle = std::min(min_angle, angle);
      max_angle = std::max(max_angle, angle);
    }
    previous = w;
  }
  result.wobble_rms_deg =
      DegreesFromRadians(std::sqrt(sum_sq / static_cast<double>(rotations.size())));
  result.spin_range_deg = DegreesFromRadians(max_angle - min_angle);

  if (result.wobble_rms_deg > options.max_wobble_rms_deg) {
    throw RefusedInput("axis calibration: the rotations do not share a common axis (RMS wobble " +
                       Deg(result.wobble_rms_deg) + " > " + Deg(options.max_wobble_rms_deg) +
                       "); spin the tool about its shaft without tilting it");
  }
  if (result.spin_range_deg < options.min_spin_deg) {
    throw RefusedInput("axis calibration: the tool turned only " + Deg(result.spin_range_deg) +
                       " about its shaft, less than the " + Deg(options.min_spin_deg) +
                       " needed; spin it further");
  }
  return result;
}

Eigen::Vector3d ShaftTowardsMarkers(const Eigen::Vector3d& shaft_in_tool,
                                    const Eigen::Vector3d& tip_in_tool_mm) {
  CheckTip(tip_in_tool_mm);
  if (!shaft_in_tool.allFinite() || shaft_in_tool.norm() < 1e-9) {
    throw RefusedInput("tip frame: the shaft direction is zero or not finite");
  }
  const Eigen::Vector3d shaft = shaft_in_tool.normalized();
  const Eigen::Vector3d tip_to_origin = -tip_in_tool_mm.normalized();
  const double cosine = shaft.dot(tip_to_origin);
  if (std::abs(cosine) < std::sin(RadiansFromDegrees(10.0))) {
    throw RefusedInput("tip frame: the shaft is " +
                       Deg(DegreesFromRadians(std::acos(std::abs(cosine)))) +
                       " from the tip-to-markers direction, so its sign is ambiguous; check the "
                       "pivot and axis calibrations belong to the same tool");
  }
  return cosine > 0 ? shaft : Eigen::Vector3d(-shaft);
}

Rigid3 TipToToolFromPivot(const Eigen::Vector3d& tip_in_tool_mm) {
  CheckTip(tip_in_tool_mm);
  // -Z points from the tip to the origin, so Z = tip / |tip|.
  return TipFrame(tip_in_tool_mm, tip_in_tool_mm.normalized());
}

Rigid3 TipToToolFromPivotAndAxis(const Eigen::Vector3d& tip_in_tool_mm,
                                 const Eigen::Vector3d& shaft_in_tool) {
  return TipFrame(tip_in_tool_mm, -ShaftTowardsMarkers(shaft_in_tool, tip_in_tool_mm));
}

}  // namespace ostnav::calibration
