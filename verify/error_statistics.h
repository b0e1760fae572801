#pragma once
// Summary statistics of measured errors as the published accuracy tables give them (S1: max,
// min, mean and standard deviation of the distance and angular errors, per region of the
// accuracy block and in total).

#include <limits>
#include <map>
#include <string>
#include <vector>

namespace ostnav::verify {

struct ErrorStatistics {
  int count = 0;
  double max = std::numeric_limits<double>::quiet_NaN();  // NaN while count is 0
  double min = std::numeric_limits<double>::quiet_NaN();
  double mean = std::numeric_limits<double>::quiet_NaN();
  double sd = std::numeric_limits<double>::quiet_NaN();  // sample standard deviation (n - 1)
  double rms = std::numeric_limits<double>::quiet_NaN();
};

// Statistics of the finite values (non-finite ones are not measurements and are skipped); sd is
// 0 for one value.
ErrorStatistics Summarize(const std::vector<double>& values);

// One probed hole of a verification run.
struct HoleMeasurement {
  int hole_id = 0;
  int region = 0;                       // 1-based region of the block
  double x_mm = 0, y_mm = 0, z_mm = 0;  // the hole's planned position (block/image frame)
  double distance_error_mm = std::numeric_limits<double>::quiet_NaN();  // taper holes
  double angle_error_deg = std::numeric_limits<double>::quiet_NaN();    // through holes
};

struct RegionStatistics {
  ErrorStatistics distance_mm;
  ErrorStatistics angle_deg;
};

struct AccuracyTable {
  std::map<int, RegionStatistics> regions;  // by region number
  RegionStatistics total;
};

AccuracyTable Tabulate(const std::vector<HoleMeasurement>& holes);

}  // namespace ostnav::verify
