#pragma once
// A surgical plan: trajectories (a drill or screw path from an entry point to a target point,
// with its diameter) and named target points, in the image frame of the CT they were planned on
// (LPS mm, see ct_volume.h). The HMD client draws it; the verification and navigation read it.
//
// The plan file is JSON:
//   {"format": "ostnav-plan", "version": 1, "coordinates": "LPS", "frame": "Image",
//    "image": "ct.mha",
//    "trajectories": [{"name": "SI screw left", "entry": [x, y, z], "target": [x, y, z],
//                      "diameter_mm": 7.3}],
//    "targets": [{"name": "tumour centre", "position": [x, y, z]}]}
// Reading checks every field (core/config_reader.h: errors say file, field and reason): unknown
// keys, names empty or given twice, an entry equal to its target, a diameter that is not
// positive. Writing is atomic and keeps the previous file (core/atomic_file.h).

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <vector>

namespace ostnav::preop {

struct Trajectory {
  std::string name;
  Eigen::Vector3d entry_lps_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d target_lps_mm = Eigen::Vector3d::Zero();
  double diameter_mm = 0;

  double LengthMm() const { return (target_lps_mm - entry_lps_mm).norm(); }
  // Unit vector from the entry towards the target.
  Eigen::Vector3d Direction() const { return (target_lps_mm - entry_lps_mm).normalized(); }
};

struct TargetPoint {
  std::string name;
  Eigen::Vector3d position_lps_mm = Eigen::Vector3d::Zero();
};

struct SurgicalPlan {
  std::string image;  // the CT the plan refers to (informative; may be empty)
  std::vector<Trajectory> trajectories;
  std::vector<TargetPoint> targets;

  // nullptr when there is none of that name.
  const Trajectory* FindTrajectory(const std::string& name) const;
  const TargetPoint* FindTarget(const std::string& name) const;
};

// Throws ConfigError (file, field, reason) for a file that is not a valid plan.
SurgicalPlan LoadSurgicalPlan(const std::filesystem::path& path);
// Throws std::invalid_argument for a plan that would not load back (see above), and
// std::runtime_error if the file cannot be written.
void SaveSurgicalPlan(const SurgicalPlan& plan, const std::filesystem::path& path);
std::string SurgicalPlanJson(const SurgicalPlan& plan);
// Empty if the plan is valid; otherwise the first problem.
std::string PlanProblem(const SurgicalPlan& plan);

// Measurements (mm, degrees at the edge).
double DistanceMm(const Eigen::Vector3d& a, const Eigen::Vector3d& b);
// The angle at `vertex` between the rays to `a` and `b`, in degrees (0 to 180).
double AngleDegrees(const Eigen::Vector3d& a, const Eigen::Vector3d& vertex,
                    const Eigen::Vector3d& b);
// The angle between two trajectories' directions, in degrees (0 to 180).
double AngleBetweenDegrees(const Trajectory& a, const Trajectory& b);
// The distance from `point` to the trajectory's segment (entry to target), mm.
double DistanceToTrajectoryMm(const Trajectory& trajectory, const Eigen::Vector3d& point);

}  // namespace ostnav::preop
