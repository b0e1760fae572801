#include "core/tag_layout.h"

#include "core/config_reader.h"

#include <set>

namespace ostnav {

std::array<Eigen::Vector3d, 4> TagCornersInTag(double tag_size_mm) {
  const double h = tag_size_mm / 2;
  return {Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0), Eigen::Vector3d(h, -h, 0),
          Eigen::Vector3d(-h, -h, 0)};
}

const TagPlacement* TagLayout::Find(int id) const {
  for (const TagPlacement& tag : tags)
    if (tag.id == id) return &tag;
  return nullptr;
}

std::vector<Eigen::Vector3d> TagLayout::CornersInBody(const TagPlacement& tag) const {
  std::vector<Eigen::Vector3d> corners;
  for (const Eigen::Vector3d& c : TagCornersInTag(tag.size_mm))
    corners.push_back(tag.tag_to_body * c);
  return corners;
}

namespace {

Eigen::Vector3d Vector3(const ConfigNode& node, std::string_view key) {
  const std::vector<double> values = node.Optional<std::vector<double>>(key, {0, 0, 0});
  if (values.size() != 3) node.FailAt(key, "expected 3 numbers");
  return {values[0], values[1], values[2]};
}

TagLayout FromNode(const ConfigNode& root) {
  TagLayout layout;
  layout.body = root.Required<std::string>("body", NotEmpty());
  layout.family = root.Optional<std::string>(
      "family", "tag36h11", OneOf({"tag36h11", "tag25h9", "tag16h5", "tagStandard41h12"}));
  const auto tags = root.Required<std::vector<ConfigNode>>("tags");
  if (tags.empty()) root.FailAt("tags", "a body needs at least one tag");
  std::set<int> ids;
  for (const ConfigNode& node : tags) {
    TagPlacement tag;
    tag.id = node.Required<int>("id", AtLeast(0));
    if (!ids.insert(tag.id).second) node.FailAt("id", "tag id repeated in the layout");
    tag.size_mm = node.Required<double>("size_mm", Positive());
    const Eigen::Vector3d rotation_deg = Vector3(node, "rotation_deg");
    tag.tag_to_body = FromRotationVector(rotation_deg * (3.14159265358979323846 / 180.0),
                                         Vector3(node, "translation_mm"));
    node.RejectUnknownKeys();
    layout.tags.push_back(tag);
  }
  root.RejectUnknownKeys();
  return layout;
}

}  // namespace

TagLayout LoadTagLayout(const std::filesystem::path& file) {
  return FromNode(LoadConfigFile(file));
}

TagLayout ParseTagLayout(const std::string& text, const std::filesystem::path& file) {
  return FromNode(ParseConfigText(text, file));
}

}  // namespace ostnav
