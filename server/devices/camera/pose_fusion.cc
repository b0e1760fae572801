#include "server/devices/camera/pose_fusion.h"

#include "core/pose_covariance.h"

#include <Eigen/Cholesky>

#include <stdexcept>

namespace ostnav::server {

PoseEstimate FusePoseEstimates(const std::vector<PoseEstimate>& estimates, int max_iterations) {
  if (estimates.empty()) throw std::invalid_argument("pose fusion: no estimates");
  std::vector<PoseCovariance> information;
  std::size_t most_certain = 0;
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    const Eigen::LLT<PoseCovariance> llt(estimates[i].covariance);
    if (llt.info() != Eigen::Success || !estimates[i].covariance.allFinite())
      throw std::invalid_argument("pose fusion: covariance " + std::to_string(i) +
                                  " is not positive definite");
    information.push_back(llt.solve(PoseCovariance::Identity()));
    if (estimates[i].covariance.trace() < estimates[most_certain].covariance.trace())
      most_certain = i;
  }
  if (estimates.size() == 1) return estimates[0];

  PoseCovariance total = PoseCovariance::Zero();
  for (const PoseCovariance& lambda : information) total += lambda;
  const Eigen::LDLT<PoseCovariance> total_ldlt(total);

  Rigid3 fused = estimates[most_certain].transform;
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    PoseTangent weighted = PoseTangent::Zero();
    for (std::size_t i = 0; i < estimates.size(); ++i)
      weighted += information[i] * Se3Log(estimates[i].transform * fused.inverse());
    const PoseTangent delta = total_ldlt.solve(weighted);
    fused = Se3Exp(delta) * fused;
    if (delta.norm() < 1e-12) break;
  }
  PoseEstimate result;
  result.transform = fused;
  result.covariance = total_ldlt.solve(PoseCovariance::Identity());
  result.covariance = 0.5 * (result.covariance + result.covariance.transpose());
  return result;
}

}  // namespace ostnav::server
