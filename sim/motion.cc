#include "sim/motion.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace ostnav::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A smooth 0 -> 1 -> 0 profile over one period (raised cosine), for back-and-forth motions.
double BackAndForth(double t, double period_s) {
  return 0.5 - 0.5 * std::cos(2 * kPi * t / period_s);
}

class StaticMotion : public Motion {
 public:
  explicit StaticMotion(const Rigid3& pose) : pose_(pose) {}
  Rigid3 ToolToTracker(double) const override { return pose_; }

 private:
  Rigid3 pose_;
};

// The tool rotated about a point fixed in the tracker frame (the tip in the divot).
Rigid3 RotatedAboutTip(const Rigid3& central, const Eigen::Vector3d& tip_in_tool,
                       const Eigen::Matrix3d& rotation_in_tracker) {
  const Eigen::Vector3d tip_in_tracker = central * tip_in_tool;
  Rigid3 pose = Rigid3::Identity();
  pose.linear() = rotation_in_tracker * central.linear();
  pose.translation() = tip_in_tracker - pose.linear() * tip_in_tool;
  return pose;
}

class PivotMotion : public Motion {
 public:
  PivotMotion(const Rigid3& central, const Eigen::Vector3d& tip, double cone_deg, double period,
              double spin_deg)
      : central_(central),
        tip_(tip),
        cone_(cone_deg * kPi / 180),
        period_(period),
        spin_(spin_deg * kPi / 180) {}

  Rigid3 ToolToTracker(double t) const override {
    // The shaft direction in the tracker frame at the central pose.
    const Eigen::Vector3d shaft = (central_.linear() * (-tip_)).normalized();
    // Tilt by the cone angle about an axis perpendicular to the shaft that turns with time.
    Eigen::Vector3d any =
        std::abs(shaft.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    const Eigen::Vector3d u = shaft.cross(any).normalized();
    const Eigen::Vector3d v = shaft.cross(u);
    const double phase = 2 * kPi * t / period_;
    const Eigen::Vector3d tilt_axis = std::cos(phase) * u + std::sin(phase) * v;
    const Eigen::Matrix3d tilt = Eigen::AngleAxisd(cone_, tilt_axis).matrix();
    const Eigen::Matrix3d spin = Eigen::AngleAxisd(spin_ * std::sin(0.37 * phase), shaft).matrix();
    return RotatedAboutTip(central_, tip_, tilt * spin);
  }

 private:
  Rigid3 central_;
  Eigen::Vector3d tip_;
  double cone_, period_, spin_;
};

class SpinMotion : public Motion {
 public:
  SpinMotion(const Rigid3& central, const Eigen::Vector3d& tip, const Eigen::Vector3d& shaft,
             double spin_deg, double period)
      : central_(central),
        tip_(tip),
        shaft_in_tracker_((central.linear() * shaft).normalized()),
        spin_(spin_deg * kPi / 180),
        period_(period) {}

  Rigid3 ToolToTracker(double t) const override {
    const double angle = spin_ * std::sin(2 * kPi * t / period_);
    return RotatedAboutTip(central_, tip_, Eigen::AngleAxisd(angle, shaft_in_tracker_).matrix());
  }

 private:
  Rigid3 central_;
  Eigen::Vector3d tip_, shaft_in_tracker_;
  double spin_, period_;
};

class SweepMotion : public Motion {
 public:
  SweepMotion(const Rigid3& from, const Rigid3& to, double period)
      : from_(from), to_(to), period_(period) {}
  Rigid3 ToolToTracker(double t) const override {
    return Interpolate(from_, to_, BackAndForth(t, period_));
  }

 private:
  Rigid3 from_, to_;
  double period_;
};

class TouchPointsMotion : public Motion {
 public:
  TouchPointsMotion(std::vector<Eigen::Vector3d> points, const Eigen::Vector3d& tip,
                    const Eigen::Matrix3d& orientation, double move_s, double dwell_s)
      : points_(std::move(points)),
        tip_(tip),
        orientation_(orientation),
        move_(move_s),
        dwell_(dwell_s) {}

  Rigid3 ToolToTracker(double t) const override {
    // Segment k: move from point k-1 to point k (move_ s), then dwell at point k (dwell_ s).
    const double segment = move_ + dwell_;
    const auto k = static_cast<std::size_t>(std::max(0.0, std::floor(t / segment)));
    Eigen::Vector3d tip_at;
    if (k >= points_.size()) {
      tip_at = points_.back();
    } else {
      const double in_segment = t - static_cast<double>(k) * segment;
      const Eigen::Vector3d start = k == 0 ? points_[0] : points_[k - 1];
      const double s = in_segment >= move_ ? 1.0 : 0.5 - 0.5 * std::cos(kPi * in_segment / move_);
      tip_at = start + s * (points_[k] - start);
    }
    Rigid3 pose = Rigid3::Identity();
    pose.linear() = orientation_;
    pose.translation() = tip_at - orientation_ * tip_;
    return pose;
  }

 private:
  std::vector<Eigen::Vector3d> points_;
  Eigen::Vector3d tip_;
  Eigen::Matrix3d orientation_;
  double move_, dwell_;
};

class PhasesMotion : public Motion {
 public:
  explicit PhasesMotion(std::vector<MotionPhase> phases) : phases_(std::move(phases)) {}

  Rigid3 ToolToTracker(double t) const override {
    double start = 0;
    for (std::size_t k = 0; k + 1 < phases_.size(); ++k) {
      if (t < start + phases_[k].duration_s) return phases_[k].motion->ToolToTracker(t - start);
      start += phases_[k].duration_s;
    }
    return phases_.back().motion->ToolToTracker(t - start);
  }

 private:
  std::vector<MotionPhase> phases_;
};

class HeadLikeMotion : public Motion {
 public:
  HeadLikeMotion(const Rigid3& base, double amplitude_mm, double amplitude_deg, unsigned seed)
      : base_(base) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> frequency(0.1, 1.0), phase(0, 2 * kPi);
    // Three sinusoids per axis; each of amplitude a/sqrt(3/2) gives RMS a per axis overall.
    const double per_term = std::sqrt(2.0 / 3.0);
    for (int axis = 0; axis < 6; ++axis) {
      const double amplitude =
          axis < 3 ? amplitude_mm * per_term : amplitude_deg * kPi / 180 * per_term;
      for (int k = 0; k < 3; ++k) {
        terms_[axis][k] = {amplitude, 2 * kPi * frequency(rng), phase(rng)};
      }
    }
  }

  Rigid3 ToolToTracker(double t) const override {
    Eigen::Matrix<double, 6, 1> offset = Eigen::Matrix<double, 6, 1>::Zero();
    for (int axis = 0; axis < 6; ++axis) {
      for (const Term& term : terms_[axis]) {
        offset[axis] += term.amplitude * std::sin(term.omega * t + term.phase);
      }
    }
    const Rigid3 delta = FromRotationVector(offset.tail<3>(), offset.head<3>());
    return base_ * delta;
  }

 private:
  struct Term {
    double amplitude = 0, omega = 0, phase = 0;
  };
  Rigid3 base_;
  Term terms_[6][3];
};

class RecordedMotion : public Motion {
 public:
  RecordedMotion(std::vector<double> times, std::vector<Rigid3> poses)
      : times_(std::move(times)), poses_(std::move(poses)) {
    if (times_.empty() || times_.size() != poses_.size()) {
      throw std::invalid_argument("a recorded motion needs as many times as poses, at least one");
    }
    if (!std::is_sorted(times_.begin(), times_.end())) {
      throw std::invalid_argument("a recorded motion's times must increase");
    }
  }

  Rigid3 ToolToTracker(double t) const override {
    if (t <= times_.front()) return poses_.front();
    if (t >= times_.back()) return poses_.back();
    const auto upper = std::upper_bound(times_.begin(), times_.end(), t);
    const std::size_t i = static_cast<std::size_t>(upper - times_.begin());
    const double span = times_[i] - times_[i - 1];
    const double s = span > 0 ? (t - times_[i - 1]) / span : 0;
    return Interpolate(poses_[i - 1], poses_[i], s);
  }

 private:
  std::vector<double> times_;
  std::vector<Rigid3> poses_;
};

}  // namespace

Rigid3 Interpolate(const Rigid3& a, const Rigid3& b, double s) {
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  Rigid3 out = Rigid3::Identity();
  out.linear() = qa.slerp(s, qb).toRotationMatrix();
  out.translation() = (1 - s) * a.translation() + s * b.translation();
  return out;
}

std::unique_ptr<Motion> MakeStatic(const Rigid3& pose) {
  return std::make_unique<StaticMotion>(pose);
}

std::unique_ptr<Motion> MakePivot(const Rigid3& central, const Eigen::Vector3d& tip,
                                  double cone_deg, double period_s, double spin_deg) {
  return std::make_unique<PivotMotion>(central, tip, cone_deg, period_s, spin_deg);
}

std::unique_ptr<Motion> MakeSpin(const Rigid3& central, const Eigen::Vector3d& tip,
                                 const Eigen::Vector3d& shaft, double spin_deg, double period_s) {
  return std::make_unique<SpinMotion>(central, tip, shaft, spin_deg, period_s);
}

std::unique_ptr<Motion> MakeSweep(const Rigid3& from, const Rigid3& to, double period_s) {
  return std::make_unique<SweepMotion>(from, to, period_s);
}

std::unique_ptr<Motion> MakeTouchPoints(const std::vector<Eigen::Vector3d>& points,
                                        const Eigen::Vector3d& tip,
                                        const Eigen::Matrix3d& orientation, double move_s,
                                        double dwell_s) {
  if (points.empty()) throw std::invalid_argument("touching points needs at least one point");
  return std::make_unique<TouchPointsMotion>(points, tip, orientation, move_s, dwell_s);
}

std::unique_ptr<Motion> MakePhases(std::vector<MotionPhase> phases) {
  if (phases.empty()) throw std::invalid_argument("a phased motion needs at least one phase");
  for (const MotionPhase& phase : phases) {
    if (!phase.motion) throw std::invalid_argument("a phase without a motion");
    if (!(phase.duration_s > 0)) throw std::invalid_argument("a phase must last longer than 0 s");
  }
  return std::make_unique<PhasesMotion>(std::move(phases));
}

std::unique_ptr<Motion> MakeHeadLike(const Rigid3& base, double amplitude_mm, double amplitude_deg,
                                     unsigned seed) {
  return std::make_unique<HeadLikeMotion>(base, amplitude_mm, amplitude_deg, seed);
}

std::unique_ptr<Motion> MakeRecorded(std::vector<double> times_s, std::vector<Rigid3> poses) {
  return std::make_unique<RecordedMotion>(std::move(times_s), std::move(poses));
}

}  // namespace ostnav::sim
