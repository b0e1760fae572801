#include "verify/astm_evaluation.h"

#include "core/refused_input.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

namespace ostnav::verify {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTiltBinDeg = 10;

template <typename... Parts>
std::string Join(const Parts&... parts) {
  std::string text;
  ((text += parts), ...);
  return text;
}

// Measurements of one point and its truth (reference frame).
struct Group {
  Eigen::Vector3d truth = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> measured;
};

Eigen::Vector3d MeanOf(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) sum += p;
  return sum / static_cast<double>(points.size());
}

BiasPrecision OfGroups(const std::vector<Group>& groups) {
  BiasPrecision r;
  double bias_sum = 0, squares = 0, max = 0;
  int biased = 0, freedom = 0;
  for (const Group& g : groups) {
    if (g.measured.empty()) continue;
    const Eigen::Vector3d mean = MeanOf(g.measured);
    bias_sum += (mean - g.truth).norm();
    ++biased;
    for (const Eigen::Vector3d& m : g.measured) {
      squares += (m - mean).squaredNorm();
      max = std::max(max, (m - g.truth).norm());
    }
    freedom += static_cast<int>(g.measured.size()) - 1;
    r.count += static_cast<int>(g.measured.size());
  }
  if (biased == 0) return r;
  r.bias_mm = bias_sum / biased;
  r.max_mm = max;
  if (freedom > 0) r.precision_mm = std::sqrt(squares / freedom);
  return r;
}

BiasPrecision OfSignedErrors(const std::vector<double>& errors) {
  BiasPrecision r;
  const ErrorStatistics s = Summarize(errors);
  r.count = s.count;
  if (s.count == 0) return r;
  r.bias_mm = s.mean;
  r.precision_mm = s.sd;
  r.max_mm = std::max(std::abs(s.max), std::abs(s.min));
  return r;
}

// The tip (reference frame) of every usable frame, with the shaft direction.
struct TipFrame {
  Eigen::Vector3d tip;
  Eigen::Vector3d shaft;
};
std::vector<TipFrame> Tips(const Capture& capture, const Eigen::Vector3d& tip_in_stylus,
                           const Eigen::Vector3d& shaft_in_stylus) {
  std::vector<TipFrame> tips;
  for (const TrackedFrame& frame : capture) {
    const TimedPose pose = StylusToReference(frame);
    if (!pose.ok()) continue;
    tips.push_back({pose.transform * tip_in_stylus, pose.transform.linear() * shaft_in_stylus});
  }
  return tips;
}

std::optional<Eigen::Vector3d> MeanTip(const Capture& dwell, const Eigen::Vector3d& tip_in_stylus) {
  std::vector<Eigen::Vector3d> tips;
  for (const TipFrame& f : Tips(dwell, tip_in_stylus, Eigen::Vector3d::UnitZ())) {
    tips.push_back(f.tip);
  }
  if (tips.empty()) return std::nullopt;
  return MeanOf(tips);
}

void CheckCount(const std::string& what, std::size_t recorded, std::size_t planned) {
  if (recorded == planned) return;
  throw RefusedInput(Join("the ASTM recording has ", std::to_string(recorded), ' ', what,
                          " but the plan has ", std::to_string(planned)));
}

// Everything measured at one placement, before it is summarised.
struct PlacementData {
  std::vector<Group> points;
  std::vector<double> distance_errors;
  Group repeatability;
  Group orientation;
  std::vector<double> tilts_deg;  // one per orientation.measured
};

AstmResult Summarise(const std::string& name, const std::vector<const PlacementData*>& data) {
  AstmResult r;
  r.placement = name;
  std::vector<Group> points, repeatability, orientation;
  std::vector<double> distances;
  for (const PlacementData* d : data) {
    points.insert(points.end(), d->points.begin(), d->points.end());
    distances.insert(distances.end(), d->distance_errors.begin(), d->distance_errors.end());
    repeatability.push_back(d->repeatability);
    orientation.push_back(d->orientation);
  }
  r.single_point = OfGroups(points);
  r.point_distance = OfSignedErrors(distances);
  r.repeatability = OfGroups(repeatability);
  r.orientation = OfGroups(orientation);
  // Tilt bins: the displacement of each bin's mean tip from the placement's mean tip, pooled.
  std::vector<Eigen::Vector3d> bin_sums;
  std::vector<int> bin_counts;
  std::vector<double> bin_offsets;
  for (const PlacementData* d : data) {
    if (d->orientation.measured.empty()) continue;
    const Eigen::Vector3d mean = MeanOf(d->orientation.measured);
    std::vector<Eigen::Vector3d> sums;
    std::vector<int> counts;
    for (std::size_t i = 0; i < d->tilts_deg.size(); ++i) {
      const auto bin = static_cast<std::size_t>(std::lround(d->tilts_deg[i] / kTiltBinDeg));
      if (bin >= sums.size())
        sums.resize(bin + 1, Eigen::Vector3d::Zero()), counts.resize(bin + 1, 0);
      sums[bin] += d->orientation.measured[i] - mean;
      ++counts[bin];
      r.orientation_max_tilt_deg = std::max(r.orientation_max_tilt_deg, d->tilts_deg[i]);
    }
    if (sums.size() > bin_sums.size()) {
      bin_sums.resize(sums.size(), Eigen::Vector3d::Zero());
      bin_counts.resize(sums.size(), 0);
      bin_offsets.resize(sums.size(), 0);
    }
    for (std::size_t b = 0; b < sums.size(); ++b) {
      if (counts[b] == 0) continue;
      // Weighted by frames: the offset magnitude of this placement's bin mean.
      bin_offsets[b] += counts[b] * (sums[b] / counts[b]).norm();
      bin_counts[b] += counts[b];
    }
  }
  for (std::size_t b = 0; b < bin_counts.size(); ++b) {
    TiltBin bin;
    // Bins centred on multiples of 10 degrees, where the plan holds the stylus.
    bin.from_deg = std::max(0.0, (b - 0.5) * kTiltBinDeg);
    bin.to_deg = (b + 0.5) * kTiltBinDeg;
    bin.count = bin_counts[b];
    if (bin.count > 0) bin.mean_offset_mm = bin_offsets[b] / bin.count;
    r.orientation_bins.push_back(bin);
  }
  return r;
}

}  // namespace

AstmEvaluation EvaluateAstm(const AstmRecording& recording, const AstmPlan& plan,
                            const preop::AccuracyBlock& block,
                            const Eigen::Vector3d& tip_in_stylus_mm,
                            const Eigen::Vector3d& shaft_in_stylus,
                            const Rigid3& reference_to_image) {
  CheckCount("placements", recording.size(), plan.placements.size());
  const Rigid3 image_to_reference = reference_to_image.inverse(Eigen::Isometry);
  const auto truth_of = [&](int hole_id) {
    return Eigen::Vector3d(image_to_reference * HoleById(block, hole_id).position_mm);
  };
  AstmEvaluation e;
  std::vector<PlacementData> data(recording.size());
  for (std::size_t p = 0; p < recording.size(); ++p) {
    const AstmPlacementRecording& rec = recording[p];
    const std::string& name = plan.placements[p];
    CheckCount(Join("rounds at placement '", name, "'"), rec.rounds.size(),
               static_cast<std::size_t>(plan.point_rounds));
    CheckCount(Join("repeatability touches at placement '", name, "'"), rec.repeatability.size(),
               static_cast<std::size_t>(plan.repeatability_touches));
    PlacementData& d = data[p];
    const std::size_t n_points = plan.point_hole_ids.size();
    for (int id : plan.point_hole_ids) d.points.push_back({truth_of(id), {}});
    for (std::size_t round = 0; round < rec.rounds.size(); ++round) {
      CheckCount(Join("touches in round ", std::to_string(round + 1), " at placement '", name, "'"),
                 rec.rounds[round].size(), n_points);
      std::vector<std::optional<Eigen::Vector3d>> touched(n_points);
      for (std::size_t i = 0; i < n_points; ++i) {
        touched[i] = MeanTip(rec.rounds[round][i], tip_in_stylus_mm);
        const std::string hole = std::to_string(plan.point_hole_ids[i]);
        if (!touched[i]) {
          e.warnings.push_back(Join("placement '", name, "', round ", std::to_string(round + 1),
                                    ": no usable frame at hole ", hole));
          continue;
        }
        d.points[i].measured.push_back(*touched[i]);
        e.samples.push_back({name, "point", hole, static_cast<int>(round + 1),
                             std::numeric_limits<double>::quiet_NaN(),
                             (*touched[i] - d.points[i].truth).norm()});
      }
      for (std::size_t a = 0; a < n_points; ++a) {
        for (std::size_t b = a + 1; b < n_points; ++b) {
          if (!touched[a] || !touched[b]) continue;
          const double error =
              (*touched[a] - *touched[b]).norm() - (d.points[a].truth - d.points[b].truth).norm();
          d.distance_errors.push_back(error);
          e.samples.push_back({name, "distance",
                               Join(std::to_string(plan.point_hole_ids[a]), '-',
                                    std::to_string(plan.point_hole_ids[b])),
                               static_cast<int>(round + 1),
                               std::numeric_limits<double>::quiet_NaN(), error});
        }
      }
    }
    d.repeatability.truth = truth_of(plan.repeatability_hole_id);
    for (std::size_t touch = 0; touch < rec.repeatability.size(); ++touch) {
      const auto tip = MeanTip(rec.repeatability[touch], tip_in_stylus_mm);
      if (!tip) {
        e.warnings.push_back(Join("placement '", name, "': repeatability touch ",
                                  std::to_string(touch + 1), " has no usable frame"));
        continue;
      }
      d.repeatability.measured.push_back(*tip);
      e.samples.push_back({name, "repeatability", std::to_string(plan.repeatability_hole_id),
                           static_cast<int>(touch + 1), std::numeric_limits<double>::quiet_NaN(),
                           (*tip - d.repeatability.truth).norm()});
    }
    d.orientation.truth = truth_of(plan.orientation_hole_id);
    const Eigen::Vector3d hole_axis =
        image_to_reference.linear() * HoleById(block, plan.orientation_hole_id).axis;
    for (std::size_t hold = 0; hold < rec.orientation.size(); ++hold) {
      const std::vector<TipFrame> frames =
          Tips(rec.orientation[hold], tip_in_stylus_mm, shaft_in_stylus);
      if (frames.empty()) {
        e.warnings.push_back(Join("placement '", name, "': orientation hold ",
                                  std::to_string(hold + 1), " has no usable frame"));
        continue;
      }
      Eigen::Vector3d tip = Eigen::Vector3d::Zero(), shaft = Eigen::Vector3d::Zero();
      for (const TipFrame& f : frames) tip += f.tip, shaft += f.shaft;
      tip /= static_cast<double>(frames.size());
      const double tilt =
          std::acos(std::clamp(shaft.normalized().dot(hole_axis), -1.0, 1.0)) * 180 / kPi;
      d.orientation.measured.push_back(tip);
      d.tilts_deg.push_back(tilt);
      e.samples.push_back({name, "orientation", std::to_string(plan.orientation_hole_id),
                           static_cast<int>(hold + 1), tilt, (tip - d.orientation.truth).norm()});
    }
    e.placements.push_back(Summarise(name, {&d}));
  }
  std::vector<const PlacementData*> all;
  for (const PlacementData& d : data) all.push_back(&d);
  e.total = Summarise("all", all);
  return e;
}

}  // namespace ostnav::verify
