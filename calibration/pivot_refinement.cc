#include "calibration/pivot_refinement.h"

#include <ceres/ceres.h>

#include <cmath>
#include <memory>
#include <stdexcept>

namespace ostnav::calibration {
namespace {

// e = R * tip + t - pivot, with its (constant) Jacobians R and -I. The model is linear; only the
// robust loss makes the problem iterative.
class PivotResidual final : public ceres::SizedCostFunction<3, 3, 3> {
 public:
  explicit PivotResidual(const Rigid3& stylus_to_reference)
      : rotation_(stylus_to_reference.linear()), translation_(stylus_to_reference.translation()) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Eigen::Vector3d> tip_in_tool(parameters[0]);
    const Eigen::Map<const Eigen::Vector3d> pivot_in_reference(parameters[1]);
    Eigen::Map<Eigen::Vector3d> error(residuals);
    error = rotation_ * tip_in_tool + translation_ - pivot_in_reference;
    if (jacobians != nullptr) {
      using RowMajor3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
      if (jacobians[0] != nullptr) {
        Eigen::Map<RowMajor3> d_error_d_tip(jacobians[0]);
        d_error_d_tip = rotation_;
      }
      if (jacobians[1] != nullptr) {
        Eigen::Map<RowMajor3> d_error_d_pivot(jacobians[1]);
        d_error_d_pivot = -RowMajor3::Identity();
      }
    }
    return true;
  }

 private:
  Eigen::Matrix3d rotation_;
  Eigen::Vector3d translation_;
};

std::unique_ptr<ceres::LossFunction> MakeLoss(const PivotRefinementOptions& options) {
  switch (options.loss) {
    case RobustLoss::kHuber:
      return std::make_unique<ceres::HuberLoss>(options.loss_scale_mm);
    case RobustLoss::kCauchy:
      return std::make_unique<ceres::CauchyLoss>(options.loss_scale_mm);
  }
  throw std::invalid_argument("RefinePivot: unknown robust loss");
}

}  // namespace

PivotEstimate RefinePivot(const std::vector<Rigid3>& stylus_to_reference,
                          const PivotEstimate& initial, const PivotRefinementOptions& options) {
  if (stylus_to_reference.empty()) throw std::invalid_argument("RefinePivot: no poses");
  if (!(options.loss_scale_mm > 0) || !std::isfinite(options.loss_scale_mm)) {
    throw std::invalid_argument("RefinePivot: loss_scale_mm must be a positive number");
  }
  if (options.max_iterations < 1) {
    throw std::invalid_argument("RefinePivot: max_iterations must be at least 1");
  }

  PivotEstimate estimate = initial;
  // One loss object shared by every residual block, owned here.
  const std::unique_ptr<ceres::LossFunction> loss = MakeLoss(options);
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  for (const Rigid3& pose : stylus_to_reference) {
    problem.AddResidualBlock(new PivotResidual(pose), loss.get(), estimate.tip_in_tool_mm.data(),
                             estimate.pivot_in_reference_mm.data());
  }

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  solver_options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    throw std::runtime_error("RefinePivot: Ceres found no usable solution: " + summary.message);
  }
  return estimate;
}

}  // namespace ostnav::calibration
