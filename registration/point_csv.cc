#include "registration/point_csv.h"

#include "core/atomic_file.h"
#include "core/refused_input.h"

#include <charconv>
#include <cmath>
#include <map>
#include <optional>
#include <set>

namespace ostnav::registration {
namespace {

std::string_view Trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(Trim(line.substr(start, comma - start)));
    if (comma == std::string_view::npos) return fields;
    start = comma + 1;
  }
}

// The whole field as a finite double, or nothing. A leading '+' is accepted.
std::optional<double> ParseNumber(std::string_view field) {
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  if (field.empty()) return std::nullopt;
  double value = 0;
  const auto [end, error] = std::from_chars(field.data(), field.data() + field.size(), value);
  if (error != std::errc() || end != field.data() + field.size() || !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

std::string Quoted(std::string_view s) {
  // Built by appending: "'" + std::string(s) trips GCC 12's false -Wrestrict at -O3.
  std::string quoted(1, '\'');
  quoted.append(s);
  quoted.push_back('\'');
  return quoted;
}

}  // namespace

NamedPoints ParsePointCsv(std::string_view text, const std::string& source_name) {
  NamedPoints result;
  std::size_t expected_fields = 0;  // 3 or 4, set by the first row (header or data)
  std::map<std::string, int, std::less<>> line_of_name;
  bool first_row = true;

  // A UTF-8 byte order mark (spreadsheets write one) is an encoding marker, not data.
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);

  int line_number = 0;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t newline = text.find('\n', start);
    std::string_view line = text.substr(start, newline - start);
    start = newline == std::string_view::npos ? text.size() + 1 : newline + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);  // CRLF files
    const std::string_view content = Trim(line);
    if (content.empty() || content.front() == '#') continue;

    const std::string where = source_name + ":" + std::to_string(line_number) + ": ";
    const std::vector<std::string_view> fields = SplitFields(content);
    if (fields.size() != 3 && fields.size() != 4) {
      throw PointCsvError(where + "expected 3 fields (x,y,z) or 4 (name,x,y,z), found " +
                          std::to_string(fields.size()));
    }
    if (expected_fields != 0 && fields.size() != expected_fields) {
      throw PointCsvError(where + "found " + std::to_string(fields.size()) +
                          " fields but the first row has " + std::to_string(expected_fields) +
                          ": all rows must be x,y,z or all name,x,y,z");
    }
    expected_fields = fields.size();
    const std::size_t first_coordinate = fields.size() - 3;

    std::optional<double> xyz[3];
    int numbers = 0;
    for (int k = 0; k < 3; ++k) {
      xyz[k] = ParseNumber(fields[first_coordinate + k]);
      if (xyz[k]) ++numbers;
    }
    if (first_row && numbers == 0) {  // a header row
      first_row = false;
      continue;
    }
    first_row = false;
    for (int k = 0; k < 3; ++k) {
      if (!xyz[k]) {
        throw PointCsvError(
            where + "field " + std::to_string(first_coordinate + k + 1) + " (" + "xyz"[k] +
            ") is " + Quoted(fields[first_coordinate + k]) + ", not a finite number" +
            (numbers == 0 ? " (a header row is allowed only as the first row)" : ""));
      }
    }

    std::string name;
    if (fields.size() == 4) {
      if (fields[0].empty()) throw PointCsvError(where + "the name (field 1) is empty");
      name = std::string(fields[0]);
      const auto [it, inserted] = line_of_name.emplace(name, line_number);
      if (!inserted) {
        throw PointCsvError(where + "name " + Quoted(name) + " is already used on line " +
                            std::to_string(it->second));
      }
    }
    result.names.push_back(std::move(name));
    result.points.emplace_back(*xyz[0], *xyz[1], *xyz[2]);
  }
  if (result.points.empty()) throw PointCsvError(source_name + ": no points");
  return result;
}

NamedPoints ReadPointCsv(const std::filesystem::path& path) {
  std::string text;
  try {
    text = ReadFile(path);
  } catch (const std::runtime_error& e) {
    throw PointCsvError(e.what());
  }
  return ParsePointCsv(text, path.string());
}

namespace {

std::string JoinNames(const std::vector<std::string>& names) {
  std::string joined;
  for (const std::string& name : names) joined += (joined.empty() ? "" : ", ") + Quoted(name);
  return joined;
}

// Name -> index, refusing unnamed lists and duplicates.
std::map<std::string, std::size_t, std::less<>> IndexByName(const NamedPoints& list,
                                                            const char* list_name) {
  if (list.names.size() != list.points.size()) {
    throw RefusedInput(std::string(list_name) + " list has " + std::to_string(list.names.size()) +
                       " names for " + std::to_string(list.points.size()) + " points");
  }
  std::map<std::string, std::size_t, std::less<>> index;
  for (std::size_t i = 0; i < list.names.size(); ++i) {
    if (list.names[i].empty()) {
      throw RefusedInput(std::string(list_name) + " point " + std::to_string(i + 1) +
                         " has no name: pairing by name needs name,x,y,z rows");
    }
    if (!index.emplace(list.names[i], i).second) {
      throw RefusedInput(std::string(list_name) + " list has the name " + Quoted(list.names[i]) +
                         " twice");
    }
  }
  return index;
}

}  // namespace

PointPairs PairByName(const NamedPoints& moving, const NamedPoints& fixed) {
  const auto moving_index = IndexByName(moving, "moving");
  const auto fixed_index = IndexByName(fixed, "fixed");

  std::vector<std::string> only_moving, only_fixed;
  for (const std::string& name : moving.names) {
    if (!fixed_index.contains(name)) only_moving.push_back(name);
  }
  for (const std::string& name : fixed.names) {
    if (!moving_index.contains(name)) only_fixed.push_back(name);
  }
  if (!only_moving.empty() || !only_fixed.empty()) {
    std::string message = "the point lists do not have the same names:";
    if (!only_moving.empty())
      message += " only in the moving list: " + JoinNames(only_moving) + ";";
    if (!only_fixed.empty()) message += " only in the fixed list: " + JoinNames(only_fixed) + ";";
    message.pop_back();
    throw RefusedInput(message);
  }

  PointPairs pairs;
  for (std::size_t i = 0; i < moving.points.size(); ++i) {
    pairs.names.push_back(moving.names[i]);
    pairs.moving.push_back(moving.points[i]);
    pairs.fixed.push_back(fixed.points[fixed_index.find(moving.names[i])->second]);
  }
  return pairs;
}

}  // namespace ostnav::registration
