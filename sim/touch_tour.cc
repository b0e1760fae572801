#include "sim/touch_tour.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace ostnav::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The waiting pose is this far above the first stop's lifted tip.
constexpr double kWaitAboveMm = 30;

// 0 -> 0, 1 -> 1, smooth at both ends.
double Ease(double s) {
  return 0.5 - 0.5 * std::cos(kPi * std::clamp(s, 0.0, 1.0));
}

class TouchTourMotion : public Motion {
 public:
  TouchTourMotion(std::vector<TourStop> stops, const Eigen::Vector3d& tip_in_tool,
                  TourTiming timing)
      : stops_(std::move(stops)), tip_(tip_in_tool), timing_(timing) {
    if (stops_.empty()) throw std::invalid_argument("a touch tour needs at least one stop");
    if (tip_.norm() < 1e-9) throw std::invalid_argument("the tip is at the tool origin");
    if (!(timing_.move_s > 0) || !(timing_.start_s >= 0) || !(timing_.lift_mm >= 0)) {
      throw std::invalid_argument("a touch tour needs move_s > 0, start_s >= 0, lift_mm >= 0");
    }
    const Eigen::Vector3d shaft_in_tool = -tip_.normalized();
    for (TourStop& stop : stops_) {
      if (stop.shaft_in_tracker.norm() < 1e-9 || !(stop.dwell_s >= 0)) {
        throw std::invalid_argument("a touch tour stop needs a shaft direction and dwell_s >= 0");
      }
      stop.shaft_in_tracker.normalize();
      rotations_.push_back(Eigen::Quaterniond::FromTwoVectors(shaft_in_tool, stop.shaft_in_tracker)
                               .toRotationMatrix());
      cycle_s_ += timing_.move_s + stop.dwell_s;
    }
  }

  Rigid3 ToolToTracker(double t) const override {
    if (t < timing_.start_s) return Waiting();
    double in_cycle = t - timing_.start_s;
    const bool first_cycle = in_cycle < cycle_s_;
    if (timing_.loop) {
      in_cycle = std::fmod(in_cycle, cycle_s_);
    } else if (!first_cycle) {
      return At(stops_.size() - 1, rotations_.back());
    }
    for (std::size_t k = 0; k < stops_.size(); ++k) {
      if (in_cycle < timing_.move_s) {
        const double s = in_cycle / timing_.move_s;
        return k == 0 && first_cycle ? FirstMove(s) : Moving(k, s);
      }
      in_cycle -= timing_.move_s;
      if (in_cycle < stops_[k].dwell_s) return Dwelling(k, in_cycle);
      in_cycle -= stops_[k].dwell_s;
    }
    return At(stops_.size() - 1, rotations_.back());
  }

 private:
  // The tool with its tip at `tip_at` and turned by `rotation`.
  Rigid3 Pose(const Eigen::Vector3d& tip_at, const Eigen::Matrix3d& rotation) const {
    Rigid3 pose = Rigid3::Identity();
    pose.linear() = rotation;
    pose.translation() = tip_at - rotation * tip_;
    return pose;
  }
  Rigid3 At(std::size_t k, const Eigen::Matrix3d& rotation) const {
    return Pose(stops_[k].tip_in_tracker, rotation);
  }
  Eigen::Vector3d LiftedTip(std::size_t k) const {
    return stops_[k].tip_in_tracker + timing_.lift_mm * stops_[k].shaft_in_tracker;
  }
  // Waiting, well above the first stop (farther than a hole's gate: not taken for a touch).
  Rigid3 Waiting() const {
    return Pose(LiftedTip(0) + kWaitAboveMm * stops_[0].shaft_in_tracker, rotations_[0]);
  }
  // From the waiting pose down into the first stop.
  Rigid3 FirstMove(double s) const {
    const double f = Ease(s);
    const Eigen::Vector3d from = LiftedTip(0) + kWaitAboveMm * stops_[0].shaft_in_tracker;
    return Pose((1 - f) * from + f * stops_[0].tip_in_tracker, rotations_[0]);
  }

  // Into stop k from the previous one (the last one, for the first stop of a cycle).
  Rigid3 Moving(std::size_t k, double s) const {
    const std::size_t from = k == 0 ? stops_.size() - 1 : k - 1;
    // Thirds: out of the previous hole, across (turning), into this one.
    if (s < 1.0 / 3) {
      const double f = Ease(3 * s);
      return Pose((1 - f) * stops_[from].tip_in_tracker + f * LiftedTip(from), rotations_[from]);
    }
    if (s < 2.0 / 3) {
      const double f = Ease(3 * s - 1);
      const Eigen::Quaterniond a(rotations_[from]), b(rotations_[k]);
      return Pose((1 - f) * LiftedTip(from) + f * LiftedTip(k), a.slerp(f, b).toRotationMatrix());
    }
    const double f = Ease(3 * s - 2);
    return Pose((1 - f) * LiftedTip(k) + f * stops_[k].tip_in_tracker, rotations_[k]);
  }

  // In stop k, `t` seconds after arriving: still, or rocking about a line across the shaft
  // through the tip (twice either way over the dwell).
  Rigid3 Dwelling(std::size_t k, double t) const {
    const TourStop& stop = stops_[k];
    if (stop.rock_deg == 0 || stop.dwell_s == 0) return At(k, rotations_[k]);
    const Eigen::Vector3d across = stop.shaft_in_tracker.unitOrthogonal();
    const double angle = stop.rock_deg * kPi / 180 * std::sin(4 * kPi * t / stop.dwell_s);
    return At(k, Eigen::AngleAxisd(angle, across).toRotationMatrix() * rotations_[k]);
  }

  std::vector<TourStop> stops_;
  std::vector<Eigen::Matrix3d> rotations_;  // per stop: the tool's orientation in it
  Eigen::Vector3d tip_;
  TourTiming timing_;
  double cycle_s_ = 0;
};

}  // namespace

std::unique_ptr<Motion> MakeTouchTour(std::vector<TourStop> stops,
                                      const Eigen::Vector3d& tip_in_tool, TourTiming timing) {
  return std::make_unique<TouchTourMotion>(std::move(stops), tip_in_tool, timing);
}

}  // namespace ostnav::sim
