#include "verify/live_touches.h"

#include "core/rigid_transform.h"
#include "verify/s1_plan.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

namespace ostnav::verify {
namespace {

// `count` of `ids`, taken region by region in turn, each region in its plan order.
std::vector<int> RoundRobin(const preop::AccuracyBlock& block, const std::vector<int>& ids,
                            int count) {
  std::map<int, std::vector<int>> by_region;
  for (int id : ids) by_region[HoleById(block, id).region].push_back(id);
  std::vector<int> chosen;
  for (std::size_t round = 0; round < ids.size() && static_cast<int>(chosen.size()) < count;
       ++round) {
    for (const auto& [region, region_ids] : by_region) {
      if (round < region_ids.size() && static_cast<int>(chosen.size()) < count) {
        chosen.push_back(region_ids[round]);
      }
    }
  }
  return chosen;
}

// Concatenates with += (GCC 12 -O3 warns falsely on "x" + std::string chains).
template <typename... Parts>
std::string Join(const Parts&... parts) {
  std::string text;
  ((text += parts), ...);
  return text;
}

}  // namespace

const char* ToString(TouchOutcome outcome) {
  switch (outcome) {
    case TouchOutcome::kCounted:
      return "counted";
    case TouchOutcome::kCountedFar:
      return "counted far";
    case TouchOutcome::kNearOtherHole:
      return "near another hole";
    case TouchOutcome::kNearNoHole:
      return "near no hole";
    case TouchOutcome::kRepeat:
      return "repeat";
  }
  return "unknown";
}

LivePlan PlanLiveSession(const preop::AccuracyBlock& block, int targets, int through) {
  const S1Plan s1 = PlanS1Session(block);
  const int max_targets = static_cast<int>(s1.target_hole_ids.size());
  const int max_through = static_cast<int>(s1.axis_hole_ids.size());
  if (targets < 0 || targets > max_targets) {
    throw std::invalid_argument(Join("target holes: ", std::to_string(targets),
                                     " is not from 0 to ", std::to_string(max_targets)));
  }
  if (through < 0 || through > max_through) {
    throw std::invalid_argument(Join("through holes: ", std::to_string(through),
                                     " is not from 0 to ", std::to_string(max_through)));
  }
  if (targets + through == 0) throw std::invalid_argument("a live session needs at least a hole");
  LivePlan plan;
  plan.target_hole_ids = RoundRobin(block, s1.target_hole_ids, targets);
  plan.axis_hole_ids = RoundRobin(block, s1.axis_hole_ids, through);
  return plan;
}

LiveTouches::LiveTouches(const preop::AccuracyBlock& block, LivePlan plan,
                         const Rigid3& reference_to_image, LiveTouchOptions options)
    : block_(block),
      plan_(std::move(plan)),
      reference_to_image_(reference_to_image),
      options_(options) {
  if (!(options_.gate_mm > 0) || !(options_.far_gate_mm >= options_.gate_mm)) {
    throw std::invalid_argument("the touch gates must be positive, the far gate not the smaller");
  }
  if (!(options_.repeat_mm >= 0)) throw std::invalid_argument("the repeat distance must be >= 0");
  if (!(options_.tip_radius_mm >= 0)) throw std::invalid_argument("the tip radius must be >= 0");
  std::set<int> seen;
  auto check = [&](int id, preop::HoleKind kind) {
    if (HoleById(block_, id).kind != kind) {
      throw std::invalid_argument(
          Join("hole ", std::to_string(id), " is not a ", ToString(kind), " hole"));
    }
    if (!seen.insert(id).second) {
      throw std::invalid_argument(Join("hole ", std::to_string(id), " is planned twice"));
    }
    order_.push_back(id);
  };
  for (int id : plan_.target_hole_ids) check(id, preop::HoleKind::kTaper);
  for (int id : plan_.axis_hole_ids) check(id, preop::HoleKind::kThrough);
  if (order_.empty()) throw std::invalid_argument("a live session needs at least one hole");
  done_.assign(order_.size(), false);
}

Eigen::Vector3d LiveTouches::ExpectedTip(int hole_id) const {
  const preop::BlockHole& hole = HoleById(block_, hole_id);
  if (options_.tip_radius_mm == 0) return hole.position_mm;
  return hole.position_mm +
         hole.axis * options_.tip_radius_mm / std::sin(block_.taper_half_angle_rad);
}

double LiveTouches::DistanceToHole(const Eigen::Vector3d& point_in_image, int hole_id) const {
  const preop::BlockHole& hole = HoleById(block_, hole_id);
  if (hole.kind == preop::HoleKind::kTaper) return (point_in_image - ExpectedTip(hole_id)).norm();
  // The axis inside the block: from the top (position) down to the bottom face.
  const double along =
      std::clamp((point_in_image - hole.position_mm).dot(-hole.axis), 0.0, hole.depth_mm);
  return (point_in_image - (hole.position_mm - along * hole.axis)).norm();
}

std::optional<int> LiveTouches::Next() const {
  for (std::size_t i = 0; i < order_.size(); ++i) {
    if (!done_[i]) return order_[i];
  }
  return std::nullopt;
}

LiveTouch LiveTouches::Add(const Eigen::Vector3d& tip_in_reference,
                           const Eigen::Vector3d& shaft_in_reference) {
  const std::optional<int> asked = Next();
  if (!asked) throw std::logic_error("every hole of the session is counted already");
  LiveTouch touch;
  touch.asked_hole_id = *asked;
  touch.kind = HoleById(block_, *asked).kind;
  touch.tip_in_image = reference_to_image_ * tip_in_reference;
  touch.distance_to_asked_mm = DistanceToHole(touch.tip_in_image, *asked);
  // The nearest other hole of the block (planned or not: the wrong hole is a wrong hole).
  int nearest_other = 0;
  double nearest_other_mm = std::numeric_limits<double>::infinity();
  for (const preop::BlockHole& hole : block_.holes) {
    if (hole.id == *asked) continue;
    const double d = DistanceToHole(touch.tip_in_image, hole.id);
    if (d < nearest_other_mm) {
      nearest_other_mm = d;
      nearest_other = hole.id;
    }
  }
  const bool repeat = previous_tip_in_image_ &&
                      (touch.tip_in_image - *previous_tip_in_image_).norm() <= options_.repeat_mm;
  previous_tip_in_image_ = touch.tip_in_image;
  const bool asked_nearest = touch.distance_to_asked_mm <= nearest_other_mm;
  if (repeat) {
    touch.outcome = TouchOutcome::kRepeat;
  } else if (touch.distance_to_asked_mm <= options_.gate_mm && asked_nearest) {
    touch.outcome = TouchOutcome::kCounted;
  } else if (nearest_other_mm <= options_.gate_mm) {
    touch.outcome = TouchOutcome::kNearOtherHole;
  } else if (touch.distance_to_asked_mm <= options_.far_gate_mm) {
    touch.outcome = TouchOutcome::kCountedFar;
  } else {
    touch.outcome = TouchOutcome::kNearNoHole;
  }
  const bool on_asked = touch.counted() || asked_nearest;
  touch.hole_id = on_asked ? *asked : nearest_other;
  touch.distance_to_hole_mm = on_asked ? touch.distance_to_asked_mm : nearest_other_mm;
  if (!touch.counted()) return touch;

  const preop::BlockHole& hole = HoleById(block_, *asked);
  if (hole.kind == preop::HoleKind::kTaper) {
    touch.error_mm = (touch.tip_in_image - ExpectedTip(*asked)).norm();
  } else {
    const Eigen::Vector3d shaft_in_image =
        (reference_to_image_.linear() * shaft_in_reference).normalized();
    touch.angle_error_deg =
        DegreesFromRadians(std::acos(std::clamp(shaft_in_image.dot(hole.axis), -1.0, 1.0)));
  }
  for (std::size_t i = 0; i < order_.size(); ++i) {
    if (order_[i] == *asked) done_[i] = true;
  }
  counted_.push_back(touch);
  return touch;
}

std::vector<int> LiveTouches::Untouched() const {
  std::vector<int> ids;
  for (std::size_t i = 0; i < order_.size(); ++i) {
    if (!done_[i]) ids.push_back(order_[i]);
  }
  return ids;
}

int LiveTouches::far_count() const {
  return static_cast<int>(std::count_if(counted_.begin(), counted_.end(), [](const LiveTouch& t) {
    return t.outcome == TouchOutcome::kCountedFar;
  }));
}

ErrorStatistics LiveTouches::RunningDistance() const {
  std::vector<double> errors;
  for (const LiveTouch& t : counted_) errors.push_back(t.error_mm);  // NaN ones are skipped
  return Summarize(errors);
}

ErrorStatistics LiveTouches::RunningAngle() const {
  std::vector<double> errors;
  for (const LiveTouch& t : counted_) errors.push_back(t.angle_error_deg);
  return Summarize(errors);
}

std::vector<HoleMeasurement> LiveTouches::Measurements() const {
  std::vector<HoleMeasurement> holes;
  for (int id : order_) {
    for (const LiveTouch& t : counted_) {
      if (t.asked_hole_id != id) continue;
      const preop::BlockHole& hole = HoleById(block_, id);
      HoleMeasurement m;
      m.hole_id = id;
      m.region = hole.region;
      m.x_mm = hole.position_mm.x();
      m.y_mm = hole.position_mm.y();
      m.z_mm = hole.position_mm.z();
      m.distance_error_mm = t.error_mm;
      m.angle_error_deg = t.angle_error_deg;
      holes.push_back(m);
    }
  }
  return holes;
}

}  // namespace ostnav::verify
