#include "registration/icp.h"

#include "core/refused_input.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <utility>

namespace ostnav::registration {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

constexpr int kMinPoints = 6;
constexpr double kTukeyEfficiency = 4.685;  // 95 % efficiency under Gaussian noise
constexpr double kHuberEfficiency = 1.345;
constexpr double kMadToSigma = 1.4826;
constexpr double kMinKernelScaleMm = 1e-3;  // exact (noise-free) data would give a zero scale

// One surface point's current match, in the surface frame.
struct Match {
  Eigen::Vector3d x;  // the point moved by the current estimate
  Eigen::Vector3d q;  // the closest surface point
  Eigen::Vector3d n;  // the surface normal there
  double distance = 0;
  double weight = 0;     // 0: not used in this iteration
  bool active = true;    // false: not part of the current phase (coarse subsampling)
  bool queried = false;  // x, q, n and distance hold a match (of an earlier iteration)
};

void CheckInput(const std::vector<Eigen::Vector3d>& points, const Rigid3& initial,
                const IcpOptions& options, const IcpAnchors& anchors) {
  if (points.size() < kMinPoints) {
    throw RefusedInput("ICP needs at least 6 points, got " + std::to_string(points.size()));
  }
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      throw RefusedInput("ICP: point " + std::to_string(i) + " is not finite");
    }
  }
  if (!initial.matrix().allFinite()) throw RefusedInput("ICP: the initial pose is not finite");
  if (options.max_iterations < 1 || options.coarse_max_points < 0 ||
      !(options.coarse_relative_error >= 0 && std::isfinite(options.coarse_relative_error)) ||
      !(options.initial_gate_mm > 0) || !(options.min_gate_mm > 0) ||
      !(options.gate_rms_multiple > 0) ||
      !(options.trim_fraction >= 0 && options.trim_fraction < 1) ||
      !(options.kernel_scale_mm >= 0) || !(options.rotation_tolerance_rad > 0) ||
      !(options.translation_tolerance_mm > 0) || !(options.min_eigenvalue_ratio >= 0) ||
      !(options.min_inlier_fraction >= 0 && options.min_inlier_fraction <= 1)) {
    throw RefusedInput(
        "ICP: invalid options (iterations >= 1, coarse points >= 0, coarse relative error finite "
        "and >= 0, gates and tolerances > 0, trim fraction in [0, 1), kernel scale >= 0, inlier "
        "fraction in [0, 1])");
  }
  if (anchors.in_points_frame.size() != anchors.in_surface_frame.size()) {
    throw RefusedInput("ICP: " + std::to_string(anchors.in_points_frame.size()) +
                       " anchor points but " + std::to_string(anchors.in_surface_frame.size()) +
                       " partners on the surface side");
  }
  for (size_t i = 0; i < anchors.in_points_frame.size(); ++i) {
    if (!anchors.in_points_frame[i].allFinite() || !anchors.in_surface_frame[i].allFinite()) {
      throw RefusedInput("ICP: anchor " + std::to_string(i) + " is not finite");
    }
  }
  if (!(anchors.weight >= 0) || !std::isfinite(anchors.weight)) {
    throw RefusedInput("ICP: the anchor weight must be finite and >= 0");
  }
}

double Median(std::vector<double> values) {
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

double KernelWeight(RobustKernel kernel, double residual, double scale) {
  const double u = std::abs(residual) / scale;
  switch (kernel) {
    case RobustKernel::kTukey:
      return u < 1 ? (1 - u * u) * (1 - u * u) : 0.0;
    case RobustKernel::kHuber:
      return u <= 1 ? 1.0 : 1.0 / u;
    case RobustKernel::kNone:
      break;
  }
  return 1.0;
}

// Points usable with the metric: point-to-plane needs a normal (zero on a zero-area triangle).
bool Usable(const Match& match, IcpMetric metric) {
  return match.active && (metric == IcpMetric::kPointToPoint || match.n.squaredNorm() > 0);
}

// Coarse phase: weight 1 for the matches within the gate, minus the farthest trim_fraction.
void WeightTrimmed(std::vector<Match>& matches, double gate, const IcpOptions& options) {
  std::vector<double> gated;
  for (const Match& match : matches) {
    if (match.distance <= gate && Usable(match, options.metric)) gated.push_back(match.distance);
  }
  double threshold = gate;
  const size_t keep = static_cast<size_t>(
      std::ceil((1.0 - options.trim_fraction) * static_cast<double>(gated.size())));
  if (keep > 0 && keep < gated.size()) {
    std::nth_element(gated.begin(), gated.begin() + static_cast<std::ptrdiff_t>(keep - 1),
                     gated.end());
    threshold = gated[keep - 1];
  }
  for (Match& match : matches) {
    match.weight =
        match.distance <= gate && match.distance <= threshold && Usable(match, options.metric)
            ? 1.0
            : 0.0;
  }
}

// Fine phase: kernel weights for the matches within the gate; returns the kernel scale used.
double WeightRobust(std::vector<Match>& matches, double gate, const IcpOptions& options) {
  std::vector<double> gated;
  for (const Match& match : matches) {
    if (match.distance <= gate && Usable(match, options.metric)) gated.push_back(match.distance);
  }
  double scale = options.kernel_scale_mm;
  if (scale == 0 && !gated.empty()) {
    const double efficiency =
        options.kernel == RobustKernel::kTukey ? kTukeyEfficiency : kHuberEfficiency;
    scale = std::max(kMinKernelScaleMm, efficiency * kMadToSigma * Median(gated));
  }
  for (Match& match : matches) {
    match.weight = match.distance <= gate && Usable(match, options.metric)
                       ? KernelWeight(options.kernel, match.distance, scale)
                       : 0.0;
  }
  return scale;
}

struct Increment {
  bool constrained = true;
  std::string weak_direction;                          // when not constrained
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero();  // rotation vector, rad, about `center`
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
};

std::string DescribeWeakDirection(const Vector6d& direction, const Eigen::Vector3d& center) {
  std::ostringstream text;
  text.precision(3);
  const Eigen::Vector3d rotation = direction.head<3>();
  const Eigen::Vector3d translation = direction.tail<3>();
  if (rotation.norm() >= translation.norm()) {
    const Eigen::Vector3d axis = rotation.normalized();
    text << "rotation about the axis (" << axis.x() << ", " << axis.y() << ", " << axis.z()
         << ") through (" << center.x() << ", " << center.y() << ", " << center.z() << ") mm";
  } else {
    const Eigen::Vector3d along = translation.normalized();
    text << "translation along (" << along.x() << ", " << along.y() << ", " << along.z() << ")";
  }
  return text.str();
}

// Gauss-Newton step of the linearised problem about the weighted centroid c of the moved points:
//   x' = R(w) (x - c) + c + t  ~  x + w x (x - c) + t.
// Unknowns scaled as [L w, t] with L the RMS radius about c, so both halves are in mm.
Increment SolveIncrement(const std::vector<Match>& matches, const IcpOptions& options,
                         const IcpAnchors& anchors, const Rigid3& points_to_surface) {
  Increment increment;
  double weight_sum = 0;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  for (const Match& match : matches) {
    weight_sum += match.weight;
    center += match.weight * match.x;
  }
  center /= weight_sum;
  double radius2 = 0;
  for (const Match& match : matches) radius2 += match.weight * (match.x - center).squaredNorm();
  const double radius = std::sqrt(radius2 / weight_sum);
  increment.center = center;
  if (!(radius > 0)) {
    increment.constrained = false;
    increment.weak_direction = "every rotation (the points coincide)";
    return increment;
  }

  Matrix6d a = Matrix6d::Zero();
  Vector6d b = Vector6d::Zero();
  auto add_point_to_point = [&](const Eigen::Vector3d& x, const Eigen::Vector3d& target,
                                double weight) {
    const Eigen::Vector3d arm = (x - center) / radius;
    Eigen::Matrix<double, 3, 6> jacobian;
    jacobian << 0, arm.z(), -arm.y(), 1, 0, 0,  //
        -arm.z(), 0, arm.x(), 0, 1, 0,          //
        arm.y(), -arm.x(), 0, 0, 0, 1;          // -[arm]x and I
    a.noalias() += weight * jacobian.transpose() * jacobian;
    b.noalias() += weight * jacobian.transpose() * (x - target);
  };
  for (const Match& match : matches) {
    if (match.weight <= 0) continue;
    if (options.metric == IcpMetric::kPointToPlane) {
      Vector6d jacobian;
      jacobian << (match.x - center).cross(match.n) / radius, match.n;
      a.noalias() += match.weight * jacobian * jacobian.transpose();
      b.noalias() += match.weight * jacobian * match.n.dot(match.x - match.q);
    } else {
      add_point_to_point(match.x, match.q, match.weight);
    }
  }
  if (anchors.weight > 0) {
    for (size_t i = 0; i < anchors.in_points_frame.size(); ++i) {
      add_point_to_point(points_to_surface * anchors.in_points_frame[i],
                         anchors.in_surface_frame[i], anchors.weight);
    }
  }

  const Eigen::SelfAdjointEigenSolver<Matrix6d> eigen(a);
  const double largest = eigen.eigenvalues()(5);
  if (!(largest > 0) || eigen.eigenvalues()(0) < options.min_eigenvalue_ratio * largest) {
    increment.constrained = false;
    increment.weak_direction = DescribeWeakDirection(eigen.eigenvectors().col(0), center);
    return increment;
  }
  const Vector6d delta = a.ldlt().solve(-b);
  increment.rotation = delta.head<3>() / radius;
  increment.translation = delta.tail<3>();
  return increment;
}

Rigid3 AsTransform(const Increment& increment) {
  Rigid3 step = Rigid3::Identity();
  step.linear() = FromRotationVector(increment.rotation).linear();
  step.translation() = increment.center - step.linear() * increment.center + increment.translation;
  return step;
}

// Anderson acceleration of the coarse phase (AA-ICP, Pavlov et al. 2018), with one step of
// history. An ICP iteration is a fixed-point map G of the pose; from the last two residuals
// f = G(x) - x it extrapolates along the direction in which the iterates keep going, by at most
// the last change of G(x) (gamma in [-1, 0]: never backwards, never wild). The coarse phase
// crawls linearly towards the basin of the fine phase (steps shrinking about 2-fold); this cuts
// it by about one iteration from 10 deg / 10 mm, two from 30 deg / 30 mm (bench/icp_bench.cc).
// Poses are 6-vectors relative to the first pose: the rotation vector times the points' RMS
// radius (so both halves are in mm) and the displacement of the points' centroid.
class CoarseAcceleration {
 public:
  // `current`: the pose the matches were found at; `plain`: the ICP update G(current).
  Rigid3 Next(const Rigid3& current, const Rigid3& plain, const std::vector<Match>& matches) {
    if (!started_) Start(current, matches);
    const Vector6d x = Coordinates(current);
    const Vector6d g = Coordinates(plain);
    const Vector6d f = g - x;
    Vector6d next = g;
    if (has_history_) {
      const Vector6d f_change = f - previous_f_;
      const double denominator = f_change.squaredNorm();
      if (denominator > 0) {
        const double gamma = std::clamp(f.dot(f_change) / denominator, -1.0, 0.0);
        next = g - gamma * (g - previous_g_);
      }
    }
    previous_f_ = f;
    previous_g_ = g;
    has_history_ = true;
    return Pose(next);
  }

 private:
  void Start(const Rigid3& reference, const std::vector<Match>& matches) {
    reference_ = reference;
    double weight = 0, radius2 = 0;
    for (const Match& match : matches) {
      if (match.weight <= 0) continue;
      center_ += match.x;
      weight += 1;
    }
    center_ /= weight;  // the iteration used at least kMinPoints points
    for (const Match& match : matches) {
      if (match.weight > 0) radius2 += (match.x - center_).squaredNorm();
    }
    radius_ = std::max(std::sqrt(radius2 / weight), 1e-6);
    started_ = true;
  }
  Vector6d Coordinates(const Rigid3& pose) const {
    const Rigid3 relative = pose * reference_.inverse();
    Vector6d x;
    x << radius_ * ToRotationVector(relative.linear()), relative * center_ - center_;
    return x;
  }
  Rigid3 Pose(const Vector6d& x) const {
    Rigid3 relative = Rigid3::Identity();
    relative.linear() = FromRotationVector(x.head<3>() / radius_).linear();
    relative.translation() = center_ + x.tail<3>() - relative.linear() * center_;
    return relative * reference_;
  }

  bool started_ = false;
  bool has_history_ = false;
  Rigid3 reference_ = Rigid3::Identity();
  Eigen::Vector3d center_ = Eigen::Vector3d::Zero();  // surface frame, at the first pose
  double radius_ = 1;
  Vector6d previous_f_ = Vector6d::Zero();
  Vector6d previous_g_ = Vector6d::Zero();
};

// The points in Morton (Z-order) order of their positions: neighbours on the surface are then
// queried one after the other and find the tree's nodes still in the cache (1.6x faster for
// queries spread over the whole head). Rigid motion keeps neighbours neighbours: sorted once.
std::vector<size_t> SpatialOrder(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d lower = points[0], upper = points[0];
  for (const Eigen::Vector3d& p : points) {
    lower = lower.cwiseMin(p);
    upper = upper.cwiseMax(p);
  }
  const Eigen::Vector3d extent = (upper - lower).cwiseMax(1e-9);
  std::vector<std::pair<std::uint32_t, size_t>> codes(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    std::uint32_t code = 0;
    for (int k = 0; k < 3; ++k) {
      const auto cell =
          static_cast<std::uint32_t>((points[i][k] - lower[k]) / extent[k] * 1023.0);  // 10 bits
      for (int bit = 0; bit < 10; ++bit) code |= ((cell >> bit) & 1u) << (3 * bit + k);
    }
    codes[i] = {code, i};
  }
  std::sort(codes.begin(), codes.end());
  std::vector<size_t> order(points.size());
  for (size_t i = 0; i < points.size(); ++i) order[i] = codes[i].second;
  return order;
}

// In the fine phase the points settle: each step is a quarter to a sixth of the one before. A
// point that moved by m since its previous query therefore gathers the triangles around it (a
// ClosestPointTree::Neighbourhood) with a reach of 0.3 m, which then answers its next queries
// exactly without a tree search while the later steps add up to less than that (when they do
// not, the next query searches again, still exactly). The gathering search prunes at the
// distance plus twice the reach, so a wider reach costs more: 0.3 m needs 3 % fewer
// instructions per registration than 0.5 m (0.25 m and 0.4 m: 2 %; bench/icp_bench.cc); it is
// kept within [kMinGatherReachMm, kMaxGatherReachMm]. A point asked for the first time, or in
// the coarse phase (steps of millimetres), does not gather.
constexpr double kGatherFraction = 0.3;
constexpr double kMinGatherReachMm = 0.02;
constexpr double kMaxGatherReachMm = 0.25;

// The queries of a pass wait mostly on memory: each reads a surface cell's list and the balls
// and triangles on it, scattered over the tree's arrays. They do not depend on each other, so
// while answering one query the pass asks for what the next ones will read (ClosestPointTree::
// PrefetchCell, three stages: a cell's slot three queries ahead, its list two ahead, its balls and
// triangles one ahead; or the triangles of the neighbourhood that will answer the next one): about
// 5 % less time per registration (bench/icp_bench.cc).
struct Query {
  size_t point;       // index into the points
  Eigen::Vector3d x;  // the point moved by the current estimate
  bool certified;     // its neighbourhood will answer it without a search
};

// `gate`: points farther from the surface are of no use to the iteration (their weight is zero),
// so their closest points are not searched for (distance infinite); infinity at the final pose.
// `relative_error` > 0: approximate closest points (ClosestPointTree::ApproximatelyClosestWithin),
// never gathering.
void FindMatches(const std::vector<Eigen::Vector3d>& points, const std::vector<size_t>& order,
                 const ClosestPointTree& surface, const Rigid3& points_to_surface, bool fine,
                 double gate, double relative_error,
                 std::vector<ClosestPointTree::Neighbourhood>& neighbourhoods,
                 std::vector<Match>& matches) {
  std::vector<Query> queries;
  queries.reserve(order.size());
  for (const size_t i : order) {
    if (!matches[i].active) continue;
    const Eigen::Vector3d x = points_to_surface * points[i];
    const ClosestPointTree::Neighbourhood& neighbourhood = neighbourhoods[i];
    const double reach = neighbourhood.reach_mm();
    queries.push_back(
        {i, x, reach > 0 && (x - neighbourhood.center()).squaredNorm() < reach * reach});
  }
  const size_t n = queries.size();
  const ClosestPointTree::Neighbourhood* previous = nullptr;  // of the point before in `order`
  for (size_t k = 0; k < n; ++k) {
    if (k + 3 < n && !queries[k + 3].certified) surface.PrefetchCell(queries[k + 3].x, 1);
    if (k + 2 < n && !queries[k + 2].certified) surface.PrefetchCell(queries[k + 2].x, 2);
    if (k + 1 < n) {
      const Query& next = queries[k + 1];
      if (next.certified) {
        surface.Prefetch(neighbourhoods[next.point]);
      } else {
        surface.PrefetchCell(next.x, 3);
      }
    }
    const size_t i = queries[k].point;
    const Eigen::Vector3d& x = queries[k].x;
    Match& match = matches[i];
    // A point asked for the first time starts from its spatial neighbour's triangles: a hint a
    // few millimetres away is far better than none.
    if (!match.queried && previous != nullptr) neighbourhoods[i] = *previous;
    SurfacePoint closest;
    if (relative_error > 0) {
      closest = surface.ApproximatelyClosestWithin(x, gate, relative_error, neighbourhoods[i]);
    } else {
      const double reach = fine && match.queried
                               ? std::clamp(kGatherFraction * (x - match.x).norm(),
                                            kMinGatherReachMm, kMaxGatherReachMm)
                               : 0.0;
      closest = surface.ClosestWithin(x, gate, neighbourhoods[i], reach);
    }
    previous = &neighbourhoods[i];
    match.x = x;
    match.queried = true;
    match.q = closest.point;
    match.n = closest.normal;
    match.distance = closest.distance_mm;
  }
}

double WeightedRms(const std::vector<Match>& matches) {
  double sum = 0, weight = 0;
  for (const Match& match : matches) {
    if (match.weight <= 0) continue;
    sum += match.distance * match.distance;
    weight += 1;
  }
  return weight > 0 ? std::sqrt(sum / weight) : 0.0;
}

}  // namespace

const char* ToString(IcpStop stop) {
  switch (stop) {
    case IcpStop::kConverged:
      return "converged";
    case IcpStop::kMaxIterations:
      return "maximum number of iterations reached";
    case IcpStop::kTooFewInliers:
      return "too few points fit the surface";
    case IcpStop::kUnconstrained:
      return "the surface does not constrain every direction";
  }
  return "unknown";
}

IcpResult RegisterPointsToSurface(const std::vector<Eigen::Vector3d>& points,
                                  const ClosestPointTree& surface,
                                  const Rigid3& initial_points_to_surface,
                                  const IcpOptions& options, const IcpAnchors& anchors) {
  CheckInput(points, initial_points_to_surface, options, anchors);
  IcpResult result;
  Rigid3 points_to_surface = initial_points_to_surface;
  std::vector<ClosestPointTree::Neighbourhood> neighbourhoods(points.size());
  std::vector<Match> matches(points.size());
  const std::vector<size_t> order = SpatialOrder(points);
  double gate = options.initial_gate_mm;
  bool coarse = true;
  bool finished = false;
  // Coarse subsampling: every stride-th point.
  const size_t stride =
      options.coarse_max_points > 0
          ? std::max<size_t>(1,
                             (points.size() + static_cast<size_t>(options.coarse_max_points) - 1) /
                                 static_cast<size_t>(options.coarse_max_points))
          : 1;
  auto set_active = [&](bool subsample) {
    for (size_t i = 0; i < matches.size(); ++i) matches[i].active = !subsample || i % stride == 0;
  };
  set_active(true);
  constexpr double kCoarseToleranceFactor = 10;
  // Coarse steps over this times the coarse tolerance are large: the next closest points may be
  // approximate (IcpOptions::coarse_relative_error).
  constexpr double kLargeStepFactor = 10;
  bool large_steps = true;
  CoarseAcceleration acceleration;

  for (int iteration = 0; iteration < options.max_iterations && !finished; ++iteration) {
    const double relative_error = coarse && large_steps ? options.coarse_relative_error : 0.0;
    FindMatches(points, order, surface, points_to_surface, !coarse, gate, relative_error,
                neighbourhoods, matches);
    if (coarse || options.kernel == RobustKernel::kNone) {
      WeightTrimmed(matches, gate, options);
    } else {
      WeightRobust(matches, gate, options);
    }
    const auto used = std::count_if(matches.begin(), matches.end(),
                                    [](const Match& match) { return match.weight > 0; });
    if (used < kMinPoints) {
      result.stop = IcpStop::kTooFewInliers;
      result.message = "only " + std::to_string(used) + " points within " + FormatShortest(gate) +
                       " mm of the surface in iteration " + std::to_string(iteration + 1);
      finished = true;
      break;
    }
    const Increment increment = SolveIncrement(matches, options, anchors, points_to_surface);
    if (!increment.constrained) {
      result.stop = IcpStop::kUnconstrained;
      result.message =
          "the surface under the points does not determine the " + increment.weak_direction;
      finished = true;
      break;
    }
    const Rigid3 plain = AsTransform(increment) * points_to_surface;
    points_to_surface = coarse ? acceleration.Next(points_to_surface, plain, matches) : plain;
    ++result.iterations;

    const double factor = coarse ? kCoarseToleranceFactor : 1.0;
    const bool small = increment.rotation.norm() < factor * options.rotation_tolerance_rad &&
                       increment.translation.norm() < factor * options.translation_tolerance_mm;
    large_steps =
        increment.rotation.norm() > kLargeStepFactor * factor * options.rotation_tolerance_rad ||
        increment.translation.norm() > kLargeStepFactor * factor * options.translation_tolerance_mm;
    if (coarse) {
      ++result.coarse_iterations;
      gate = std::clamp(options.gate_rms_multiple * WeightedRms(matches), options.min_gate_mm,
                        std::max(gate, options.min_gate_mm));
      if (small) {
        coarse = false;
        set_active(false);
        // Without a robust phase the trimmed phase continues on all points to full tolerance.
      }
    } else if (small) {
      result.stop = IcpStop::kConverged;
      finished = true;
    }
  }
  if (!finished) {
    result.stop = IcpStop::kMaxIterations;
    result.message = "still moving after " + std::to_string(options.max_iterations) + " iterations";
  }

  // The final pose, with the distances and inliers recomputed there for every point.
  result.points_to_surface = points_to_surface;
  set_active(false);
  FindMatches(points, order, surface, points_to_surface, true,
              std::numeric_limits<double>::infinity(), 0.0, neighbourhoods, matches);
  if (options.kernel == RobustKernel::kNone || coarse) {
    WeightTrimmed(matches, gate, options);
  } else {
    WeightRobust(matches, gate, options);
  }
  result.distances_mm.resize(points.size());
  result.inliers.resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    result.distances_mm[i] = matches[i].distance;
    result.inliers[i] = matches[i].weight > 0;
  }
  result.inlier_count =
      static_cast<int>(std::count(result.inliers.begin(), result.inliers.end(), true));
  result.rms_mm = WeightedRms(matches);

  if (result.stop == IcpStop::kConverged) {
    const double needed = std::max<double>(
        kMinPoints, options.min_inlier_fraction * static_cast<double>(points.size()));
    if (result.inlier_count < needed) {
      result.stop = IcpStop::kTooFewInliers;
      result.message = "only " + std::to_string(result.inlier_count) + " of " +
                       std::to_string(points.size()) + " points fit the surface at the end";
    } else {
      result.converged = true;
      result.message = "converged after " + std::to_string(result.iterations) + " iterations; " +
                       std::to_string(result.inlier_count) + " of " +
                       std::to_string(points.size()) + " points fit, RMS " +
                       FormatShortest(std::round(result.rms_mm * 1000) / 1000) + " mm";
    }
  }
  return result;
}

}  // namespace ostnav::registration
