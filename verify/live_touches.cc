#include "verify/live_touches.h"

#include "verify/s1_plan.h"

#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

namespace ostnav::verify {

std::vector<int> PlanLiveHoles(const preop::AccuracyBlock& block, int count,
                               double min_separation_mm) {
  if (count < 1) throw std::invalid_argument("a live session needs at least one hole");
  // The S1 targets, region by region in their plan order.
  std::map<int, std::vector<int>> by_region;
  for (int id : PlanS1Session(block).target_hole_ids) {
    by_region[HoleById(block, id).region].push_back(id);
  }
  std::map<int, std::size_t> cursor;  // the next candidate of each region
  std::vector<int> chosen;
  std::vector<Eigen::Vector3d> positions;
  auto far_enough = [&](const Eigen::Vector3d& p) {
    for (const Eigen::Vector3d& q : positions) {
      if ((p - q).norm() < min_separation_mm) return false;
    }
    return true;
  };
  bool progress = true;
  while (static_cast<int>(chosen.size()) < count && progress) {
    progress = false;
    for (auto& [region, ids] : by_region) {
      if (static_cast<int>(chosen.size()) >= count) break;
      std::size_t& at = cursor[region];
      while (at < ids.size() && !far_enough(HoleById(block, ids[at]).position_mm)) ++at;
      if (at == ids.size()) continue;
      chosen.push_back(ids[at]);
      positions.push_back(HoleById(block, ids[at]).position_mm);
      ++at;
      progress = true;
    }
  }
  if (static_cast<int>(chosen.size()) < count) {
    std::string message = "the block has only ";
    message += std::to_string(chosen.size());
    message += " target holes at least ";
    message += std::to_string(static_cast<int>(min_separation_mm));
    message += " mm apart (hands-free touches must be 15 mm apart), not ";
    message += std::to_string(count);
    throw std::invalid_argument(message);
  }
  return chosen;
}

LiveTouches::LiveTouches(const preop::AccuracyBlock& block, std::vector<int> hole_ids,
                         const Rigid3& reference_to_image, double gate_mm, double tip_radius_mm)
    : block_(block),
      plan_(std::move(hole_ids)),
      reference_to_image_(reference_to_image),
      gate_mm_(gate_mm),
      tip_radius_mm_(tip_radius_mm),
      touched_(plan_.size(), false) {
  if (plan_.empty()) throw std::invalid_argument("a live session needs at least one hole");
  if (!(gate_mm_ > 0)) throw std::invalid_argument("the touch gate must be positive");
  if (!(tip_radius_mm_ >= 0)) throw std::invalid_argument("the tip radius must be >= 0");
  for (int id : plan_) {
    if (HoleById(block_, id).kind != preop::HoleKind::kTaper) {
      throw std::invalid_argument("hole " + std::to_string(id) + " is not a taper hole");
    }
  }
}

Eigen::Vector3d LiveTouches::ExpectedTip(int hole_id) const {
  const preop::BlockHole& hole = HoleById(block_, hole_id);
  if (tip_radius_mm_ == 0) return hole.position_mm;
  return hole.position_mm + hole.axis * tip_radius_mm_ / std::sin(block_.taper_half_angle_rad);
}

std::optional<int> LiveTouches::Next() const {
  for (std::size_t i = 0; i < plan_.size(); ++i) {
    if (!touched_[i]) return plan_[i];
  }
  return std::nullopt;
}

LiveTouch LiveTouches::Add(const Eigen::Vector3d& tip_in_reference) {
  const std::optional<int> asked = Next();
  if (!asked) throw std::logic_error("every hole of the session is touched already");
  LiveTouch touch;
  touch.asked_hole_id = *asked;
  touch.tip_in_image = reference_to_image_ * tip_in_reference;
  std::size_t nearest = plan_.size();
  double nearest_mm = std::numeric_limits<double>::infinity();
  std::size_t asked_index = 0;
  for (std::size_t i = 0; i < plan_.size(); ++i) {
    if (touched_[i]) continue;
    if (plan_[i] == *asked) asked_index = i;
    const double d = (touch.tip_in_image - ExpectedTip(plan_[i])).norm();
    if (d < nearest_mm) {
      nearest_mm = d;
      nearest = i;
    }
  }
  touch.within_gate = nearest_mm <= gate_mm_;
  const std::size_t index = touch.within_gate ? nearest : asked_index;
  touch.hole_id = plan_[index];
  touch.error_mm = (touch.tip_in_image - ExpectedTip(touch.hole_id)).norm();
  touched_[index] = true;
  touches_.push_back(touch);
  return touch;
}

std::vector<int> LiveTouches::Untouched() const {
  std::vector<int> ids;
  for (std::size_t i = 0; i < plan_.size(); ++i) {
    if (!touched_[i]) ids.push_back(plan_[i]);
  }
  return ids;
}

ErrorStatistics LiveTouches::Running() const {
  std::vector<double> errors;
  for (const LiveTouch& t : touches_) errors.push_back(t.error_mm);
  return Summarize(errors);
}

std::vector<HoleMeasurement> LiveTouches::Measurements() const {
  std::vector<HoleMeasurement> holes;
  for (int id : plan_) {
    for (const LiveTouch& t : touches_) {
      if (t.hole_id != id) continue;
      const preop::BlockHole& hole = HoleById(block_, id);
      HoleMeasurement m;
      m.hole_id = id;
      m.region = hole.region;
      m.x_mm = hole.position_mm.x();
      m.y_mm = hole.position_mm.y();
      m.z_mm = hole.position_mm.z();
      m.distance_error_mm = t.error_mm;
      holes.push_back(m);
    }
  }
  return holes;
}

}  // namespace ostnav::verify
