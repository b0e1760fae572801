#include "ndi/tool_geometry.h"

namespace ostnav::ndi {

double MarkerDistanceMm(const ToolGeometry& geometry, std::size_t i, std::size_t j) {
  return (geometry.markers_mm.at(i) - geometry.markers_mm.at(j)).norm();
}

}  // namespace ostnav::ndi
