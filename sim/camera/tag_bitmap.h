#pragma once
// The printed pattern of one AprilTag, taken from the apriltag library's own family tables (the
// real codes, not lookalikes), as a small grid of cells: 0 black, 255 white.
//
// Geometry: the tag's "size" (what the detector and pose use) is the edge of the black border
// square, width_at_border cells. The bitmap is total_width cells wide and holds that square
// centred, with the library's white ring around it.

#include <cstdint>
#include <string>
#include <vector>

namespace ostnav::sim {

struct TagBitmap {
  std::string family;
  int id = 0;
  int total_width = 0;              // cells per side of `cells`
  int width_at_border = 0;          // cells per side of the black border square (the tag size)
  std::vector<std::uint8_t> cells;  // row-major, total_width x total_width, row 0 at the top

  std::uint8_t at(int column, int row) const { return cells[row * total_width + column]; }
  // Index of the first cell of the black border square (same in x and y).
  int border_start() const { return (total_width - width_at_border) / 2; }
};

// The bitmap of tag `id` of `family` ("tag36h11", "tag25h9", "tag16h5", "tagStandard41h12").
// Throws std::invalid_argument for an unknown family or an id outside the family.
TagBitmap MakeTagBitmap(const std::string& family, int id);

// Number of codes in the family (587 for tag36h11).
int TagFamilySize(const std::string& family);

}  // namespace ostnav::sim
