#include "ndi/tool_geometry_json.h"

#include "core/atomic_file.h"
#include "core/refused_input.h"
#include "core/rigid_transform.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <set>

namespace ostnav::ndi {
namespace {

using nlohmann::json;

[[noreturn]] void Fail(std::string_view source, std::string_view field, const std::string& why) {
  throw ToolDefinitionError("tool definition " + std::string(source) + ": field \"" +
                            std::string(field) + "\": " + why);
}

std::vector<Eigen::Vector3d> Points(const json& value, std::string_view source,
                                    std::string_view field) {
  if (!value.is_array()) Fail(source, field, "must be an array of [x, y, z]");
  std::vector<Eigen::Vector3d> points;
  for (std::size_t i = 0; i < value.size(); ++i) {
    const json& p = value[i];
    if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() ||
        !p[2].is_number()) {
      Fail(source, field, "entry " + std::to_string(i) + " is not [x, y, z] numbers");
    }
    points.emplace_back(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
    if (!points.back().allFinite())
      Fail(source, field, "entry " + std::to_string(i) + " is not finite");
  }
  return points;
}

double Number(const json& object, std::string_view key, std::string_view source) {
  const json& value = object.at(std::string(key));
  if (!value.is_number()) Fail(source, key, "must be a number");
  const double number = value.get<double>();
  if (!std::isfinite(number)) Fail(source, key, "must be finite");
  return number;
}

std::string Text(const json& object, std::string_view key, std::string_view source) {
  const json& value = object.at(std::string(key));
  if (!value.is_string()) Fail(source, key, "must be a string");
  return value.get<std::string>();
}

void RefuseDegenerate(const ToolGeometry& g, std::string_view source) {
  const std::string where = "tool definition " + std::string(source) + ": ";
  const std::size_t n = g.markers_mm.size();
  if (n < 3 || n > 20) {
    throw RefusedInput(where + std::to_string(n) + " markers; a tracked tool needs 3 to 20");
  }
  std::size_t far_i = 0, far_j = 1;
  double farthest = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const double d = MarkerDistanceMm(g, i, j);
      if (d < kMinimumMarkerSpacingMm) {
        throw RefusedInput(where + "markers " + std::to_string(i + 1) + " and " +
                           std::to_string(j + 1) + " are " + FormatShortest(d) +
                           " mm apart (same marker twice?)");
      }
      if (d > farthest) farthest = d, far_i = i, far_j = j;
    }
  }
  const Eigen::Vector3d axis = (g.markers_mm[far_j] - g.markers_mm[far_i]) / farthest;
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d offset = g.markers_mm[k] - g.markers_mm[far_i];
    if ((offset - offset.dot(axis) * axis).norm() > kCollinearToleranceMm) return;
  }
  throw RefusedInput(where + "all markers lie on one line: their rotation about it is unknown");
}

}  // namespace

ToolGeometry ParseToolGeometryJson(std::string_view text, std::string_view source) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    throw ToolDefinitionError("tool definition " + std::string(source) + ": not JSON: " + e.what());
  }
  if (!root.is_object()) Fail(source, "(top level)", "must be an object");
  static const std::set<std::string> kKeys = {"name",
                                              "part_number",
                                              "markers_mm",
                                              "normals",
                                              "minimum_markers",
                                              "max_fit_error_mm",
                                              "max_marker_angle_deg"};
  for (const auto& [key, value] : root.items()) {
    if (!kKeys.contains(key)) Fail(source, key, "unknown key");
  }
  for (const char* key : {"name", "markers_mm"}) {
    if (!root.contains(key)) Fail(source, key, "missing (required)");
  }

  ToolGeometry g;
  g.name = Text(root, "name", source);
  if (g.name.empty()) Fail(source, "name", "must not be empty");
  if (root.contains("part_number")) g.part_number = Text(root, "part_number", source);
  g.markers_mm = Points(root["markers_mm"], source, "markers_mm");
  if (root.contains("normals")) {
    g.marker_normals = Points(root["normals"], source, "normals");
    if (g.marker_normals.size() != g.markers_mm.size()) {
      Fail(source, "normals",
           std::to_string(g.marker_normals.size()) + " normals for " +
               std::to_string(g.markers_mm.size()) + " markers");
    }
  } else {
    g.marker_normals.assign(g.markers_mm.size(), Eigen::Vector3d::Zero());
  }
  RefuseDegenerate(g, source);

  g.minimum_markers = static_cast<int>(g.markers_mm.size());
  if (root.contains("minimum_markers")) {
    const json& value = root["minimum_markers"];
    if (!value.is_number_integer()) Fail(source, "minimum_markers", "must be an integer");
    g.minimum_markers = value.get<int>();
    if (g.minimum_markers < 3 || g.minimum_markers > static_cast<int>(g.markers_mm.size())) {
      Fail(source, "minimum_markers", "must be 3 to the number of markers");
    }
  }
  if (root.contains("max_fit_error_mm")) {
    g.max_fit_error_mm = Number(root, "max_fit_error_mm", source);
    if (g.max_fit_error_mm <= 0) Fail(source, "max_fit_error_mm", "must be positive");
  }
  if (root.contains("max_marker_angle_deg")) {
    const double degrees = Number(root, "max_marker_angle_deg", source);
    if (degrees <= 0 || degrees > 180) Fail(source, "max_marker_angle_deg", "must be in (0, 180]");
    g.max_marker_angle_rad = RadiansFromDegrees(degrees);
  }
  return g;
}

ToolGeometry LoadToolGeometryJson(const std::filesystem::path& path) {
  std::string text;
  try {
    text = ReadFile(path);
  } catch (const std::exception& e) {
    throw ToolDefinitionError("tool definition " + path.string() + ": " + e.what());
  }
  return ParseToolGeometryJson(text, path.string());
}

std::string ToolGeometryToJson(const ToolGeometry& g) {
  auto points = [](const std::vector<Eigen::Vector3d>& list) {
    json array = json::array();
    for (const Eigen::Vector3d& p : list) array.push_back({p.x(), p.y(), p.z()});
    return array;
  };
  json root;
  root["name"] = g.name;
  if (!g.part_number.empty()) root["part_number"] = g.part_number;
  root["markers_mm"] = points(g.markers_mm);
  bool any_normal = false;
  for (const Eigen::Vector3d& n : g.marker_normals) any_normal |= !n.isZero();
  if (any_normal) root["normals"] = points(g.marker_normals);
  root["minimum_markers"] = g.minimum_markers;
  root["max_fit_error_mm"] = g.max_fit_error_mm;
  root["max_marker_angle_deg"] = DegreesFromRadians(g.max_marker_angle_rad);
  return root.dump(2) + "\n";
}

}  // namespace ostnav::ndi
