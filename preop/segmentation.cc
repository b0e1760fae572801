#include "preop/segmentation.h"

#include "core/rigid_transform.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

namespace ostnav::preop {
namespace {

// Visits the 6 face neighbours of voxel `offset` at (i, j, k) that lie in the grid.
template <typename Visit>
void ForNeighbours(const VolumeGeometry& g, int i, int j, int k, Visit visit) {
  static constexpr int kSteps[6][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                       {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
  for (const auto& step : kSteps) {
    const int a = i + step[0], b = j + step[1], c = k + step[2];
    if (g.Contains(a, b, c)) visit(g.Offset(a, b, c));
  }
}

Eigen::Vector3i IndexOf(const VolumeGeometry& g, std::size_t offset) {
  const std::size_t nx = g.size.x(), ny = g.size.y();
  return {static_cast<int>(offset % nx), static_cast<int>((offset / nx) % ny),
          static_cast<int>(offset / (nx * ny))};
}

// Marks with `mark` every voxel reachable from `starts` through voxels where `inside` holds;
// `marks` must be 0 where not yet visited. Returns the number of voxels marked.
template <typename Inside>
std::size_t Flood(const VolumeGeometry& g, const std::vector<std::size_t>& starts, Inside inside,
                  int mark, std::vector<int>& marks) {
  std::vector<std::size_t> queue;
  for (std::size_t s : starts) {
    if (marks[s] == 0 && inside(s)) {
      marks[s] = mark;
      queue.push_back(s);
    }
  }
  std::size_t head = 0;
  while (head < queue.size()) {
    const std::size_t current = queue[head++];
    const Eigen::Vector3i ijk = IndexOf(g, current);
    ForNeighbours(g, ijk.x(), ijk.y(), ijk.z(), [&](std::size_t next) {
      if (marks[next] == 0 && inside(next)) {
        marks[next] = mark;
        queue.push_back(next);
      }
    });
  }
  return queue.size();
}

void RequireSameGrid(const LabelMap& a, const LabelMap& b) {
  if (a.geometry.size != b.geometry.size || a.labels.size() != b.labels.size() ||
      !a.geometry.spacing_mm.isApprox(b.geometry.spacing_mm) ||
      (a.geometry.origin_lps_mm - b.geometry.origin_lps_mm).norm() > 1e-6 ||
      !a.geometry.direction.isApprox(b.geometry.direction)) {
    throw std::invalid_argument("the two label maps are not on the same voxel grid");
  }
}

template <typename Change>
void ForSphere(const LabelMap& labels, const Eigen::Vector3d& centre, double radius,
               Change change) {
  const VolumeGeometry& g = labels.geometry;
  const Eigen::Vector3d c = g.LpsToIndex(centre);
  Eigen::Vector3i low, high;
  for (int a = 0; a < 3; ++a) {
    const double reach = radius / g.spacing_mm[a] + 1;
    low[a] = std::max(0, static_cast<int>(std::floor(c[a] - reach)));
    high[a] = std::min(g.size[a] - 1, static_cast<int>(std::ceil(c[a] + reach)));
  }
  for (int k = low.z(); k <= high.z(); ++k) {
    for (int j = low.y(); j <= high.y(); ++j) {
      for (int i = low.x(); i <= high.x(); ++i) {
        if ((g.IndexToLps(Eigen::Vector3d(i, j, k)) - centre).norm() <= radius) {
          change(g.Offset(i, j, k));
        }
      }
    }
  }
}

}  // namespace

Components LabelComponents(const VolumeGeometry& geometry, const std::vector<std::uint8_t>& mask) {
  Components result;
  result.component.assign(mask.size(), 0);
  std::vector<std::size_t> sizes;
  for (std::size_t n = 0; n < mask.size(); ++n) {
    if (mask[n] == 0 || result.component[n] != 0) continue;
    const int id = static_cast<int>(sizes.size()) + 1;
    sizes.push_back(Flood(
        geometry, {n}, [&](std::size_t v) { return mask[v] != 0; }, id, result.component));
  }
  // Renumber so that component 1 is the largest.
  std::vector<int> order(sizes.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return sizes[a] > sizes[b]; });
  std::vector<int> new_id(sizes.size() + 1, 0);
  for (std::size_t rank = 0; rank < order.size(); ++rank) {
    new_id[order[rank] + 1] = static_cast<int>(rank) + 1;
    result.sizes.push_back(sizes[order[rank]]);
  }
  for (int& c : result.component) c = new_id[c];
  return result;
}

LabelMap Threshold(const CtVolume& ct, float lower_hu, float upper_hu, std::uint8_t label) {
  LabelMap labels;
  labels.geometry = ct.geometry;
  labels.labels.resize(ct.hu.size());
  for (std::size_t n = 0; n < ct.hu.size(); ++n) {
    labels.labels[n] = ct.hu[n] >= lower_hu && ct.hu[n] <= upper_hu ? label : 0;
  }
  return labels;
}

LabelMap RegionGrow(const CtVolume& ct, const std::vector<Eigen::Vector3d>& seeds_lps_mm,
                    float lower_hu, float upper_hu, std::uint8_t label) {
  const VolumeGeometry& g = ct.geometry;
  std::vector<std::size_t> starts;
  for (const Eigen::Vector3d& seed : seeds_lps_mm) {
    const Eigen::Vector3d index = g.LpsToIndex(seed).array().round();
    const std::string where = "seed (" + FormatShortest(seed.x()) + ", " +
                              FormatShortest(seed.y()) + ", " + FormatShortest(seed.z()) + ") mm";
    if (!index.allFinite() || !g.Contains(static_cast<int>(index.x()), static_cast<int>(index.y()),
                                          static_cast<int>(index.z()))) {
      throw RefusedInput(where + " is outside the volume");
    }
    const std::size_t offset = g.Offset(static_cast<int>(index.x()), static_cast<int>(index.y()),
                                        static_cast<int>(index.z()));
    if (ct.hu[offset] < lower_hu || ct.hu[offset] > upper_hu) {
      throw RefusedInput(where + " is at " + FormatShortest(ct.hu[offset]) +
                         " HU, outside the window [" + FormatShortest(lower_hu) + ", " +
                         FormatShortest(upper_hu) + "] HU");
    }
    starts.push_back(offset);
  }
  std::vector<int> marks(ct.hu.size(), 0);
  Flood(
      g, starts, [&](std::size_t v) { return ct.hu[v] >= lower_hu && ct.hu[v] <= upper_hu; }, 1,
      marks);
  LabelMap labels;
  labels.geometry = g;
  labels.labels.resize(ct.hu.size());
  for (std::size_t n = 0; n < marks.size(); ++n) labels.labels[n] = marks[n] != 0 ? label : 0;
  return labels;
}

void KeepLargestComponent(LabelMap& labels, std::uint8_t label) {
  std::vector<std::uint8_t> mask(labels.labels.size());
  for (std::size_t n = 0; n < mask.size(); ++n) mask[n] = labels.labels[n] == label;
  const Components components = LabelComponents(labels.geometry, mask);
  for (std::size_t n = 0; n < mask.size(); ++n) {
    if (components.component[n] > 1) labels.labels[n] = 0;
  }
}

std::size_t RemoveSmallComponents(LabelMap& labels, std::uint8_t label, std::size_t min_voxels) {
  std::vector<std::uint8_t> mask(labels.labels.size());
  for (std::size_t n = 0; n < mask.size(); ++n) mask[n] = labels.labels[n] == label;
  const Components components = LabelComponents(labels.geometry, mask);
  for (std::size_t n = 0; n < mask.size(); ++n) {
    const int c = components.component[n];
    if (c > 0 && components.sizes[c - 1] < min_voxels) labels.labels[n] = 0;
  }
  return static_cast<std::size_t>(std::count_if(components.sizes.begin(), components.sizes.end(),
                                                [&](std::size_t s) { return s < min_voxels; }));
}

std::size_t FillHoles(LabelMap& labels, std::uint8_t label) {
  const VolumeGeometry& g = labels.geometry;
  std::vector<std::size_t> border;
  for (int k = 0; k < g.size.z(); ++k) {
    for (int j = 0; j < g.size.y(); ++j) {
      for (int i = 0; i < g.size.x(); ++i) {
        if (i == 0 || j == 0 || k == 0 || i == g.size.x() - 1 || j == g.size.y() - 1 ||
            k == g.size.z() - 1) {
          border.push_back(g.Offset(i, j, k));
        }
      }
    }
  }
  std::vector<int> outside(labels.labels.size(), 0);
  Flood(
      g, border, [&](std::size_t v) { return labels.labels[v] != label; }, 1, outside);
  std::size_t filled = 0;
  for (std::size_t n = 0; n < outside.size(); ++n) {
    if (outside[n] == 0 && labels.labels[n] != label) {
      labels.labels[n] = label;
      ++filled;
    }
  }
  return filled;
}

void AddSphere(LabelMap& labels, const Eigen::Vector3d& centre_lps_mm, double radius_mm,
               std::uint8_t label) {
  ForSphere(labels, centre_lps_mm, radius_mm, [&](std::size_t n) { labels.labels[n] = label; });
}

void RemoveSphere(LabelMap& labels, const Eigen::Vector3d& centre_lps_mm, double radius_mm,
                  std::uint8_t label) {
  ForSphere(labels, centre_lps_mm, radius_mm, [&](std::size_t n) {
    if (labels.labels[n] == label) labels.labels[n] = 0;
  });
}

void AddRegion(LabelMap& labels, const LabelMap& region, std::uint8_t label) {
  RequireSameGrid(labels, region);
  for (std::size_t n = 0; n < labels.labels.size(); ++n) {
    if (region.labels[n] != 0) labels.labels[n] = label;
  }
}

void RemoveRegion(LabelMap& labels, const LabelMap& region, std::uint8_t label) {
  RequireSameGrid(labels, region);
  for (std::size_t n = 0; n < labels.labels.size(); ++n) {
    if (region.labels[n] != 0 && labels.labels[n] == label) labels.labels[n] = 0;
  }
}

}  // namespace ostnav::preop
