#include "preop/surgical_plan.h"

#include "core/atomic_file.h"
#include "core/config_reader.h"
#include "core/rigid_transform.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

namespace ostnav::preop {
namespace {

Eigen::Vector3d Point(const ConfigNode& node, std::string_view key) {
  const std::vector<double> values = node.Required<std::vector<double>>(key);
  if (values.size() != 3) {
    node.FailAt(key,
                "expected [x, y, z] in mm, found " + std::to_string(values.size()) + " numbers");
  }
  return {values[0], values[1], values[2]};
}

nlohmann::ordered_json Array(const Eigen::Vector3d& v) {
  return nlohmann::ordered_json::array({v.x(), v.y(), v.z()});
}

}  // namespace

const Trajectory* SurgicalPlan::FindTrajectory(const std::string& name) const {
  for (const Trajectory& t : trajectories) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

const TargetPoint* SurgicalPlan::FindTarget(const std::string& name) const {
  for (const TargetPoint& t : targets) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

SurgicalPlan LoadSurgicalPlan(const std::filesystem::path& path) {
  const ConfigNode root = LoadConfigFile(path);
  root.Required<std::string>("format", OneOf({"ostnav-plan"}));
  root.Required<int>("version", OneOf({1}));
  root.Required<std::string>("coordinates", OneOf({"LPS"}));
  root.Optional<std::string>("frame", "Image", OneOf({"Image"}));
  SurgicalPlan plan;
  plan.image = root.Optional<std::string>("image", "");
  std::set<std::string> names;
  const auto unique_name = [&](const ConfigNode& node) {
    const std::string name = node.Required<std::string>("name", NotEmpty());
    if (!names.insert(name).second) node.FailAt("name", "'" + name + "' is used twice");
    return name;
  };
  for (const ConfigNode& node : root.Optional<std::vector<ConfigNode>>("trajectories", {})) {
    Trajectory t;
    t.name = unique_name(node);
    t.entry_lps_mm = Point(node, "entry");
    t.target_lps_mm = Point(node, "target");
    t.diameter_mm = node.Required<double>("diameter_mm", Positive());
    if (t.LengthMm() < 1e-6) node.FailAt("target", "is the same point as the entry");
    node.RejectUnknownKeys();
    plan.trajectories.push_back(t);
  }
  for (const ConfigNode& node : root.Optional<std::vector<ConfigNode>>("targets", {})) {
    TargetPoint t;
    t.name = unique_name(node);
    t.position_lps_mm = Point(node, "position");
    node.RejectUnknownKeys();
    plan.targets.push_back(t);
  }
  root.RejectUnknownKeys();
  return plan;
}

std::string PlanProblem(const SurgicalPlan& plan) {
  std::set<std::string> names;
  for (const Trajectory& t : plan.trajectories) {
    if (t.name.empty()) return "a trajectory has no name";
    if (!names.insert(t.name).second) return "the name '" + t.name + "' is used twice";
    if (!t.entry_lps_mm.allFinite() || !t.target_lps_mm.allFinite()) {
      return "trajectory '" + t.name + "' has a point that is not finite";
    }
    if (t.LengthMm() < 1e-6) return "trajectory '" + t.name + "' ends where it starts";
    if (!(t.diameter_mm > 0) || !std::isfinite(t.diameter_mm)) {
      return "trajectory '" + t.name + "' needs a positive diameter";
    }
  }
  for (const TargetPoint& t : plan.targets) {
    if (t.name.empty()) return "a target has no name";
    if (!names.insert(t.name).second) return "the name '" + t.name + "' is used twice";
    if (!t.position_lps_mm.allFinite()) return "target '" + t.name + "' is not finite";
  }
  return "";
}

std::string SurgicalPlanJson(const SurgicalPlan& plan) {
  nlohmann::ordered_json json;
  json["format"] = "ostnav-plan";
  json["version"] = 1;
  json["coordinates"] = "LPS";
  json["frame"] = "Image";
  if (!plan.image.empty()) json["image"] = plan.image;
  json["trajectories"] = nlohmann::ordered_json::array();
  for (const Trajectory& t : plan.trajectories) {
    json["trajectories"].push_back({{"name", t.name},
                                    {"entry", Array(t.entry_lps_mm)},
                                    {"target", Array(t.target_lps_mm)},
                                    {"diameter_mm", t.diameter_mm}});
  }
  json["targets"] = nlohmann::ordered_json::array();
  for (const TargetPoint& t : plan.targets) {
    json["targets"].push_back({{"name", t.name}, {"position", Array(t.position_lps_mm)}});
  }
  return json.dump(2) + "\n";
}

void SaveSurgicalPlan(const SurgicalPlan& plan, const std::filesystem::path& path) {
  const std::string problem = PlanProblem(plan);
  if (!problem.empty()) throw std::invalid_argument("plan not saved: " + problem);
  WriteFileAtomically(path, SurgicalPlanJson(plan), /*keep_previous=*/true);
}

double DistanceMm(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return (a - b).norm();
}

double AngleDegrees(const Eigen::Vector3d& a, const Eigen::Vector3d& vertex,
                    const Eigen::Vector3d& b) {
  const Eigen::Vector3d u = a - vertex, v = b - vertex;
  if (u.norm() < 1e-12 || v.norm() < 1e-12) {
    throw std::invalid_argument("an angle needs its points apart from the vertex");
  }
  // atan2 of |u x v| and u.v is accurate at every angle, unlike acos near 0 and 180.
  return DegreesFromRadians(std::atan2(u.cross(v).norm(), u.dot(v)));
}

double AngleBetweenDegrees(const Trajectory& a, const Trajectory& b) {
  const Eigen::Vector3d u = a.Direction(), v = b.Direction();
  return DegreesFromRadians(std::atan2(u.cross(v).norm(), u.dot(v)));
}

double DistanceToTrajectoryMm(const Trajectory& trajectory, const Eigen::Vector3d& point) {
  const Eigen::Vector3d d = trajectory.target_lps_mm - trajectory.entry_lps_mm;
  const double t = std::clamp((point - trajectory.entry_lps_mm).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (trajectory.entry_lps_mm + t * d - point).norm();
}

}  // namespace ostnav::preop
