#include "preop/fiducials.h"

#include "core/rigid_transform.h"
#include "preop/segmentation.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <map>

namespace ostnav::preop {
namespace {

struct Box {
  Eigen::Vector3i low{1 << 30, 1 << 30, 1 << 30};
  Eigen::Vector3i high{-1, -1, -1};
  void Add(const Eigen::Vector3i& p) {
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
};

Eigen::Vector3i IndexOf(const VolumeGeometry& g, std::size_t offset) {
  const std::size_t nx = g.size.x(), ny = g.size.y();
  return {static_cast<int>(offset % nx), static_cast<int>((offset / nx) % ny),
          static_cast<int>(offset / (nx * ny))};
}

// Locates one blob (the voxels of component `id`, inside `box`) and measures its shape.
FiducialCandidate Measure(const CtVolume& ct, const Components& components, int id,
                          const Box& box) {
  const VolumeGeometry& g = ct.geometry;
  constexpr int kNear = 2;   // voxels around the blob that hold its partial volume
  constexpr int kShell = 4;  // the background shell reaches this far
  // Distance (in voxels, Chebyshev) of each voxel in the enlarged box to the blob.
  const Eigen::Vector3i low = (box.low.array() - kShell).max(0);
  const Eigen::Vector3i high = (box.high.array() + kShell).min(g.size.array() - 1);
  const Eigen::Vector3i extent = high - low + Eigen::Vector3i::Ones();
  std::vector<int> distance(static_cast<std::size_t>(extent.prod()), 1 << 20);
  const auto local = [&](int i, int j, int k) {
    return static_cast<std::size_t>((i - low.x()) +
                                    extent.x() * ((j - low.y()) + extent.y() * (k - low.z())));
  };
  FiducialCandidate candidate;
  for (int k = box.low.z(); k <= box.high.z(); ++k) {
    for (int j = box.low.y(); j <= box.high.y(); ++j) {
      for (int i = box.low.x(); i <= box.high.x(); ++i) {
        if (components.component[g.Offset(i, j, k)] != id) continue;
        ++candidate.voxels;
        candidate.peak_hu = std::max(candidate.peak_hu, ct.At(i, j, k));
        for (int c = std::max(low.z(), k - kShell); c <= std::min(high.z(), k + kShell); ++c) {
          for (int b = std::max(low.y(), j - kShell); b <= std::min(high.y(), j + kShell); ++b) {
            for (int a = std::max(low.x(), i - kShell); a <= std::min(high.x(), i + kShell); ++a) {
              const int d = std::max({std::abs(a - i), std::abs(b - j), std::abs(c - k)});
              int& at = distance[local(a, b, c)];
              at = std::min(at, d);
            }
          }
        }
      }
    }
  }
  candidate.volume_mm3 = static_cast<double>(candidate.voxels) * g.VoxelVolumeMm3();
  std::vector<float> shell;
  for (int k = low.z(); k <= high.z(); ++k) {
    for (int j = low.y(); j <= high.y(); ++j) {
      for (int i = low.x(); i <= high.x(); ++i) {
        const int d = distance[local(i, j, k)];
        if (d > kNear && d <= kShell) shell.push_back(ct.At(i, j, k));
      }
    }
  }
  float background = 0;
  if (!shell.empty()) {
    std::nth_element(shell.begin(), shell.begin() + shell.size() / 2, shell.end());
    background = shell[shell.size() / 2];
  }
  double total = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int k = low.z(); k <= high.z(); ++k) {
    for (int j = low.y(); j <= high.y(); ++j) {
      for (int i = low.x(); i <= high.x(); ++i) {
        if (distance[local(i, j, k)] > kNear) continue;
        const double w = ct.At(i, j, k) - background;
        const Eigen::Vector3d p = g.IndexToLps(Eigen::Vector3d(i, j, k));
        total += w;
        sum += w * p;
      }
    }
  }
  if (total <= 0) {
    candidate.position_lps_mm = g.IndexToLps((box.low + box.high).cast<double>() / 2);
    candidate.rejection = "not brighter than its surroundings";
    return candidate;
  }
  candidate.position_lps_mm = sum / total;
  // Spread of the bright voxels only (weights of the core), for the shape.
  Eigen::Vector3d core_sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d core_second = Eigen::Matrix3d::Zero();
  double core_total = 0;
  for (int k = box.low.z(); k <= box.high.z(); ++k) {
    for (int j = box.low.y(); j <= box.high.y(); ++j) {
      for (int i = box.low.x(); i <= box.high.x(); ++i) {
        if (components.component[g.Offset(i, j, k)] != id) continue;
        const double w = ct.At(i, j, k) - background;
        const Eigen::Vector3d p = g.IndexToLps(Eigen::Vector3d(i, j, k));
        core_total += w;
        core_sum += w * p;
        core_second += w * p * p.transpose();
      }
    }
  }
  if (core_total <= 0) return candidate;  // no shape to measure: elongation stays 1
  const Eigen::Vector3d mean = core_sum / core_total;
  // Each voxel is a box, not a point: add its own spread so a one-voxel blob is round.
  Eigen::Matrix3d spread = core_second / core_total - mean * mean.transpose();
  spread += g.direction * (g.spacing_mm.array().square() / 12.0).matrix().asDiagonal() *
            g.direction.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(spread);
  const Eigen::Vector3d values = eigen.eigenvalues().cwiseMax(1e-9);
  candidate.elongation = std::sqrt(values.maxCoeff() / values.minCoeff());
  return candidate;
}

}  // namespace

FiducialSearch FindFiducials(const CtVolume& ct, const FiducialOptions& options) {
  const VolumeGeometry& g = ct.geometry;
  std::vector<std::uint8_t> bright(ct.hu.size());
  for (std::size_t n = 0; n < ct.hu.size(); ++n) bright[n] = ct.hu[n] >= options.threshold_hu;
  const Components components = LabelComponents(g, bright);
  std::vector<Box> boxes(components.sizes.size());
  for (std::size_t n = 0; n < components.component.size(); ++n) {
    const int c = components.component[n];
    if (c > 0) boxes[c - 1].Add(IndexOf(g, n));
  }

  FiducialSearch search;
  std::vector<FiducialCandidate> near_limits;
  const double too_large = options.max_volume_mm3 * 4;  // far beyond any marker: not measured
  for (std::size_t c = 0; c < boxes.size(); ++c) {
    const double volume = static_cast<double>(components.sizes[c]) * g.VoxelVolumeMm3();
    FiducialCandidate candidate;
    if (volume > too_large) {
      candidate.voxels = components.sizes[c];
      candidate.volume_mm3 = volume;
      candidate.position_lps_mm = g.IndexToLps((boxes[c].low + boxes[c].high).cast<double>() / 2);
      candidate.rejection = "too large for a marker (" + FormatShortest(std::round(volume)) +
                            " mm^3): an implant or metal artefact";
      search.rejected.push_back(candidate);
      continue;
    }
    candidate = Measure(ct, components, static_cast<int>(c) + 1, boxes[c]);
    if (candidate.rejection.empty()) {
      if (candidate.volume_mm3 < options.min_volume_mm3) {
        candidate.rejection = "too small (" + FormatShortest(candidate.volume_mm3) +
                              " mm^3, at least " + FormatShortest(options.min_volume_mm3) + ")";
        if (candidate.volume_mm3 >= 0.75 * options.min_volume_mm3) near_limits.push_back(candidate);
      } else if (candidate.volume_mm3 > options.max_volume_mm3) {
        candidate.rejection = "too large (" + FormatShortest(std::round(candidate.volume_mm3)) +
                              " mm^3, at most " + FormatShortest(options.max_volume_mm3) + ")";
        if (candidate.volume_mm3 <= 1.25 * options.max_volume_mm3) {
          near_limits.push_back(candidate);
        }
      } else if (candidate.elongation > options.max_elongation) {
        candidate.rejection = "too elongated (" + FormatShortest(candidate.elongation) +
                              ", at most " + FormatShortest(options.max_elongation) + ")";
        if (candidate.elongation <= 1.25 * options.max_elongation) {
          near_limits.push_back(candidate);
        }
      }
    }
    (candidate.rejection.empty() ? search.fiducials : search.rejected).push_back(candidate);
  }
  std::sort(search.fiducials.begin(), search.fiducials.end(),
            [](const FiducialCandidate& a, const FiducialCandidate& b) {
              const Eigen::Vector3d& p = a.position_lps_mm;
              const Eigen::Vector3d& q = b.position_lps_mm;
              return std::tie(p.z(), p.y(), p.x()) < std::tie(q.z(), q.y(), q.x());
            });

  const int found = static_cast<int>(search.fiducials.size());
  if (found < options.min_count) {
    search.problem = "too few fiducials: " + std::to_string(found) + " found, at least " +
                     std::to_string(options.min_count) + " needed (threshold " +
                     FormatShortest(options.threshold_hu) + " HU)";
    return search;
  }
  for (std::size_t a = 0; a < search.fiducials.size(); ++a) {
    for (std::size_t b = a + 1; b < search.fiducials.size(); ++b) {
      const double d =
          (search.fiducials[a].position_lps_mm - search.fiducials[b].position_lps_mm).norm();
      if (d < options.min_separation_mm) {
        search.problem = "ambiguous fiducials: two are " + FormatShortest(d) +
                         " mm apart (at least " + FormatShortest(options.min_separation_mm) +
                         " mm expected): one marker split in two, or two markers too close";
        return search;
      }
    }
  }
  if (!near_limits.empty()) {
    search.problem = "ambiguous fiducials: " + std::to_string(near_limits.size()) +
                     " rejected blob(s) close to the size or shape limits, e.g. " +
                     near_limits.front().rejection;
  }
  return search;
}

}  // namespace ostnav::preop
