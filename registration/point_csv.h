#pragma once
// Point lists in CSV files, for the registration command line: fiducials located with the
// tracked stylus in one file, the same fiducials picked in the CT image in another, paired by
// name.
//
// Format, one point per row, in millimetres:
//   x,y,z            (unnamed points), or
//   name,x,y,z       (named points; names are unique within a file).
// Every row of a file has the same form. Fields are trimmed of spaces and tabs; quoting is not
// supported; a leading UTF-8 byte order mark is ignored. Blank lines and lines whose first
// non-blank character is '#' are skipped. The first remaining line may be a header whose coordinate
// fields are not numbers ("name,x,y,z"); anywhere else a field that is not a finite number is an
// error.

#include <Eigen/Core>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace ostnav::registration {

// A malformed point file. The message starts with "<file>:<line>: " when a line is at fault.
class PointCsvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct NamedPoints {
  std::vector<std::string> names;       // one per point; all empty when the file has no names
  std::vector<Eigen::Vector3d> points;  // mm
  bool named() const { return !names.empty() && !names.front().empty(); }
};

// Parses the text of a point file; `source_name` (usually the path) starts every error message.
// Throws PointCsvError for a malformed row (wrong number of fields, a field that is not a finite
// number, an empty or duplicate name, a header anywhere but first) and for a file with no points.
NamedPoints ParsePointCsv(std::string_view text, const std::string& source_name);

// Reads and parses a point file. Throws PointCsvError (also when the file cannot be read).
NamedPoints ReadPointCsv(const std::filesystem::path& path);

// Two point lists paired by name, in the order of the moving list.
struct PointPairs {
  std::vector<std::string> names;
  std::vector<Eigen::Vector3d> moving;
  std::vector<Eigen::Vector3d> fixed;
};

// Pairs the points of two named lists by name. Throws RefusedInput when a list has no names,
// has a name twice, or when some names are found in only one list (the message lists them all,
// per list).
PointPairs PairByName(const NamedPoints& moving, const NamedPoints& fixed);

}  // namespace ostnav::registration
