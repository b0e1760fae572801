#include "verify/error_statistics.h"

#include <algorithm>
#include <cmath>

namespace ostnav::verify {

ErrorStatistics Summarize(const std::vector<double>& values) {
  ErrorStatistics s;
  double sum = 0, sum_squares = 0;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    if (s.count == 0) s.max = s.min = v;
    s.max = std::max(s.max, v);
    s.min = std::min(s.min, v);
    sum += v;
    sum_squares += v * v;
    ++s.count;
  }
  if (s.count == 0) return s;
  s.mean = sum / s.count;
  s.rms = std::sqrt(sum_squares / s.count);
  double deviations = 0;  // a second pass: sums of squares lose digits for small spreads
  for (double v : values) {
    if (std::isfinite(v)) deviations += (v - s.mean) * (v - s.mean);
  }
  s.sd = s.count > 1 ? std::sqrt(deviations / (s.count - 1)) : 0.0;
  return s;
}

AccuracyTable Tabulate(const std::vector<HoleMeasurement>& holes) {
  std::map<int, std::pair<std::vector<double>, std::vector<double>>> by_region;
  std::vector<double> all_distances, all_angles;
  for (const HoleMeasurement& hole : holes) {
    auto& [distances, angles] = by_region[hole.region];
    distances.push_back(hole.distance_error_mm);
    angles.push_back(hole.angle_error_deg);
    all_distances.push_back(hole.distance_error_mm);
    all_angles.push_back(hole.angle_error_deg);
  }
  AccuracyTable table;
  for (const auto& [region, errors] : by_region) {
    table.regions[region] = {Summarize(errors.first), Summarize(errors.second)};
  }
  table.total = {Summarize(all_distances), Summarize(all_angles)};
  return table;
}

}  // namespace ostnav::verify
