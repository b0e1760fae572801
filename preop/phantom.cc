#include "preop/phantom.h"

#include <nlohmann/json.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace ostnav::preop {
namespace {

constexpr double kPi = 3.14159265358979323846;

// An ellipsoid with semi-axes `radii` in its own frame, rotated about z by `yaw_rad`.
struct Ellipsoid {
  Eigen::Vector3d centre;
  Eigen::Vector3d radii;
  double yaw_rad = 0;
  bool Contains(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d local =
        Eigen::AngleAxisd(-yaw_rad, Eigen::Vector3d::UnitZ()) * (p - centre);
    return local.cwiseQuotient(radii).squaredNorm() <= 1.0;
  }
  Eigen::Vector3d ToWorld(const Eigen::Vector3d& local) const {
    return centre + Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) * local;
  }
};

// A ring in a horizontal plane: major radius, tube radius.
struct Torus {
  Eigen::Vector3d centre;
  double major = 0;
  double tube = 0;
  bool Contains(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - centre;
    const double radial = std::hypot(d.x(), d.y()) - major;
    return radial * radial + d.z() * d.z() <= tube * tube;
  }
};

struct Anatomy {
  Ellipsoid body{{0, 0, 0}, {92, 72, 58}, 0};
  Ellipsoid bladder{{0, -22, -4}, {20, 14, 14}, 0};
  Ellipsoid left_wing{{46, 14, 16}, {28, 10, 30}, RadiansOf(-25)};
  Ellipsoid right_wing{{-46, 14, 16}, {28, 10, 30}, RadiansOf(25)};
  Ellipsoid sacrum{{0, 36, 8}, {18, 10, 26}, 0};
  Torus pubic_ring{{0, -14, -28}, 30, 8};

  static double RadiansOf(double degrees) { return degrees * kPi / 180; }

  float Hu(const Eigen::Vector3d& p) const {
    if (!body.Contains(p)) return kPhantomAirHu;
    if (left_wing.Contains(p) || right_wing.Contains(p) || sacrum.Contains(p) ||
        pubic_ring.Contains(p)) {
      return kPhantomBoneHu;
    }
    if (bladder.Contains(p)) return kPhantomBladderHu;
    return kPhantomSoftTissueHu;
  }
};

bool InScrew(const PhantomScrew& screw, const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = p - screw.centre_lps_mm;
  const double along = d.dot(screw.axis);
  return std::abs(along) <= screw.length_mm / 2 &&
         (d - along * screw.axis).squaredNorm() <= screw.diameter_mm * screw.diameter_mm / 4;
}

// Uniform in (0, 1) from mt19937's fully specified output.
double Uniform(std::mt19937& random) {
  return (static_cast<double>(random()) + 0.5) / 4294967296.0;
}

double Gaussian(std::mt19937& random) {
  const double u = Uniform(random), v = Uniform(random);
  return std::sqrt(-2.0 * std::log(u)) * std::cos(2 * kPi * v);
}

// Screw sites on the wings' mid-planes, (local x, local z) mm; the wing is 14 mm thick or more
// there, so a 6 mm screw along the thin axis is wholly in bone.
constexpr double kSites[8][2] = {{-12, -12}, {12, -10}, {-10, 14}, {14, 12},
                                 {0, 0},     {-14, 2},  {12, 4},   {2, -16}};

}  // namespace

Phantom MakePelvisPhantom(const PhantomOptions& options) {
  if (options.screw_count < 1 || options.screw_count > 8) {
    throw std::invalid_argument("the phantom has 1 to 8 screws");
  }
  Phantom phantom;
  phantom.options = options;
  std::mt19937 random(options.seed);
  const Anatomy anatomy;

  VolumeGeometry& g = phantom.ct.geometry;
  g.size = options.size;
  g.spacing_mm = options.spacing_mm;
  g.origin_lps_mm = -0.5 * g.spacing_mm.cwiseProduct((g.size.array() - 1).cast<double>().matrix());
  const std::string problem = g.Problem();
  if (!problem.empty()) throw std::invalid_argument("phantom geometry: " + problem);

  // Screws alternate between the wings, with a seeded jitter of up to 2 mm on each site.
  for (int s = 0; s < options.screw_count; ++s) {
    const Ellipsoid& wing = s % 2 == 0 ? anatomy.left_wing : anatomy.right_wing;
    const double jitter_x = (Uniform(random) - 0.5) * 4, jitter_z = (Uniform(random) - 0.5) * 4;
    PhantomScrew screw;
    screw.id = s + 1;
    screw.centre_lps_mm =
        wing.ToWorld(Eigen::Vector3d(kSites[s][0] + jitter_x, 0, kSites[s][1] + jitter_z));
    screw.axis =
        Eigen::AngleAxisd(wing.yaw_rad, Eigen::Vector3d::UnitZ()) * Eigen::Vector3d::UnitY();
    phantom.screws.push_back(screw);
  }

  phantom.ct.hu.resize(g.VoxelCount());
  const Eigen::Matrix3d step = g.direction * g.spacing_mm.asDiagonal();
  const double screw_reach = 4.0 + g.spacing_mm.maxCoeff();
  for (int k = 0; k < g.size.z(); ++k) {
    for (int j = 0; j < g.size.y(); ++j) {
      for (int i = 0; i < g.size.x(); ++i) {
        const Eigen::Vector3d centre = g.IndexToLps(Eigen::Vector3d(i, j, k));
        const PhantomScrew* near = nullptr;
        for (const PhantomScrew& screw : phantom.screws) {
          if ((centre - screw.centre_lps_mm).norm() < screw_reach) near = &screw;
        }
        const int n = near != nullptr ? 6 : 2;  // samples per axis
        double sum = 0;
        for (int c = 0; c < n; ++c) {
          for (int b = 0; b < n; ++b) {
            for (int a = 0; a < n; ++a) {
              const Eigen::Vector3d offset((a + 0.5) / n - 0.5, (b + 0.5) / n - 0.5,
                                           (c + 0.5) / n - 0.5);
              const Eigen::Vector3d p = centre + step * offset;
              sum += near != nullptr && InScrew(*near, p) ? kPhantomTitaniumHu : anatomy.Hu(p);
            }
          }
        }
        const double hu = sum / (n * n * n) + options.noise_hu * Gaussian(random);
        phantom.ct.hu[g.Offset(i, j, k)] = static_cast<float>(std::round(hu));
      }
    }
  }
  return phantom;
}

std::string PhantomTruthJson(const Phantom& phantom) {
  using Json = nlohmann::ordered_json;
  const VolumeGeometry& g = phantom.ct.geometry;
  const auto array = [](const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); };
  Json truth;
  truth["format"] = "ostnav-phantom-truth";
  truth["version"] = 1;
  truth["coordinates"] = "LPS";
  truth["units"] = "mm";
  truth["generator"] = "ostnav-preop make-phantom";
  truth["seed"] = phantom.options.seed;
  truth["noise_hu"] = phantom.options.noise_hu;
  truth["geometry"] = {{"size", {g.size.x(), g.size.y(), g.size.z()}},
                       {"spacing_mm", array(g.spacing_mm)},
                       {"origin_lps_mm", array(g.origin_lps_mm)}};
  truth["materials_hu"] = {{"air", kPhantomAirHu},
                           {"soft_tissue", kPhantomSoftTissueHu},
                           {"bladder", kPhantomBladderHu},
                           {"bone", kPhantomBoneHu},
                           {"titanium", kPhantomTitaniumHu}};
  Json screws = Json::array();
  for (const PhantomScrew& s : phantom.screws) {
    screws.push_back({{"id", s.id},
                      {"centre_lps_mm", array(s.centre_lps_mm)},
                      {"axis", array(s.axis)},
                      {"diameter_mm", s.diameter_mm},
                      {"length_mm", s.length_mm}});
  }
  truth["screws"] = screws;
  return truth.dump(2) + "\n";
}

}  // namespace ostnav::preop
