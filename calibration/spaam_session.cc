#include "calibration/spaam_session.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace ostnav {

std::vector<SpaamTarget> SpaamTargets(const SpaamSessionOptions& options) {
  if (options.alignments < 6) {
    throw RefusedInput("SPAAM session: at least 6 alignments are needed, " +
                       std::to_string(options.alignments) + " configured");
  }
  if (options.width <= 0 || options.height <= 0) {
    throw RefusedInput("SPAAM session: the display size must be positive");
  }
  if (options.suggested_depths_mm.empty()) {
    throw RefusedInput("SPAAM session: at least one suggested depth is needed");
  }
  if (!(options.margin_fraction >= 0 && options.margin_fraction < 0.5)) {
    throw RefusedInput("SPAAM session: margin_fraction must be in [0, 0.5)");
  }
  // Rows close to the screen's aspect ratio; each row spans the full width, the alignments
  // shared between the rows as evenly as possible (earlier rows take the extra ones).
  const double aspect = double(options.width) / options.height;
  const int rows = std::clamp(static_cast<int>(std::lround(std::sqrt(options.alignments / aspect))),
                              2, options.alignments / 3);
  const double x0 = options.margin_fraction * (options.width - 1);
  const double x1 = (1 - options.margin_fraction) * (options.width - 1);
  const double y0 = options.margin_fraction * (options.height - 1);
  const double y1 = (1 - options.margin_fraction) * (options.height - 1);
  std::vector<SpaamTarget> targets;
  for (int row = 0; row < rows; ++row) {
    const int in_row = options.alignments / rows + (row < options.alignments % rows ? 1 : 0);
    for (int col = 0; col < in_row; ++col) {
      SpaamTarget t;
      t.index = static_cast<int>(targets.size());
      t.pixel = {x0 + (x1 - x0) * col / (in_row - 1), y0 + (y1 - y0) * row / (rows - 1)};
      t.suggested_depth_mm =
          options.suggested_depths_mm[targets.size() % options.suggested_depths_mm.size()];
      targets.push_back(t);
    }
  }
  return targets;
}

SpaamSession::SpaamSession(std::string eye, SpaamSessionOptions options)
    : eye_(std::move(eye)), options_(std::move(options)) {
  if (eye_ != "left" && eye_ != "right") {
    throw std::invalid_argument("SpaamSession: eye must be \"left\" or \"right\", got \"" + eye_ +
                                "\"");
  }
  targets_ = SpaamTargets(options_);
}

std::optional<SpaamTarget> SpaamSession::CurrentTarget() const {
  if (alignments_.size() >= targets_.size()) return std::nullopt;
  return targets_[alignments_.size()];
}

void SpaamSession::Accept(const Eigen::Vector3d& point_in_hmd) {
  const std::optional<SpaamTarget> target = CurrentTarget();
  if (!target) {
    throw RefusedInput("SPAAM session: every crosshair already has an alignment");
  }
  if (!point_in_hmd.allFinite()) {
    throw RefusedInput("SPAAM session: the tracked point is not finite");
  }
  alignments_.push_back({point_in_hmd, target->pixel});
}

void SpaamSession::Accept(const TimedPose& stylus_tip_to_tracker, const TimedPose& hmd_to_tracker) {
  if (!stylus_tip_to_tracker.ok()) {
    throw RefusedInput(std::string("SPAAM session: the stylus tip is not tracked (") +
                       std::string(ToString(stylus_tip_to_tracker.status)) + "); not recorded");
  }
  if (!hmd_to_tracker.ok()) {
    throw RefusedInput(std::string("SPAAM session: the HMD is not tracked (") +
                       std::string(ToString(hmd_to_tracker.status)) + "); not recorded");
  }
  const double skew = std::abs(stylus_tip_to_tracker.timestamp_s - hmd_to_tracker.timestamp_s);
  if (!(skew <= options_.max_pose_skew_s)) {
    throw RefusedInput("SPAAM session: the stylus and HMD poses are " + FormatShortest(skew) +
                       " s apart (at most " + FormatShortest(options_.max_pose_skew_s) +
                       "); not recorded");
  }
  Accept(hmd_to_tracker.transform.inverse() * stylus_tip_to_tracker.transform.translation());
}

bool SpaamSession::Undo() {
  if (alignments_.empty()) return false;
  alignments_.pop_back();
  return true;
}

void SpaamSession::Replace(int index, const Eigen::Vector3d& point_in_hmd) {
  if (index < 0 || index >= accepted()) {
    throw RefusedInput("SPAAM session: no alignment " + std::to_string(index) + " to redo (" +
                       std::to_string(accepted()) + " taken)");
  }
  if (!point_in_hmd.allFinite()) {
    throw RefusedInput("SPAAM session: the tracked point is not finite");
  }
  alignments_[static_cast<std::size_t>(index)].point_in_hmd = point_in_hmd;
}

bool SpaamSession::CanSolve() const {
  return accepted() >= std::max(6, options_.solve.min_alignments);
}

SpaamResult SpaamSession::Solve() const {
  return SolveSpaam(alignments_, options_.solve);
}

SpaamCalibration SpaamSession::Calibration(const SpaamResult& result) const {
  SpaamCalibration c;
  c.eye = eye_;
  c.width = options_.width;
  c.height = options_.height;
  c.matrix = result.matrix;
  c.rms_px = result.rms_px;
  c.alignments = result.used_alignments;
  return c;
}

SpaamMatrix SimulatedEye::Matrix() const {
  SpaamMatrix g = K * hmd_to_eye.matrix().topRows<3>();
  return g / g.row(2).head<3>().norm();
}

SimulatedSpaamUser::SimulatedSpaamUser(SimulatedEye eye, Options options, unsigned seed)
    : eye_(std::move(eye)), options_(options), rng_(seed) {}

Eigen::Vector3d SimulatedSpaamUser::Align(const SpaamTarget& target) {
  std::normal_distribution<double> pointing(0.0, options_.pointing_noise_px);
  std::uniform_real_distribution<double> jitter(-options_.depth_jitter_fraction,
                                                options_.depth_jitter_fraction);
  std::normal_distribution<double> tracking(0.0, options_.tracking_noise_mm);
  const auto draw = [&](auto& distribution, double sigma) {
    return sigma > 0 ? distribution(rng_) : 0.0;
  };
  // Where the eye actually sees the point: the crosshair missed by the pointing error.
  const Eigen::Vector2d seen =
      target.pixel + Eigen::Vector2d(draw(pointing, options_.pointing_noise_px),
                                     draw(pointing, options_.pointing_noise_px));
  const double depth =
      target.suggested_depth_mm * (1.0 + draw(jitter, options_.depth_jitter_fraction));
  const Eigen::Vector3d ray = eye_.K.inverse() * seen.homogeneous();  // z = 1
  const Eigen::Vector3d in_eye = depth * ray;
  const Eigen::Vector3d tracking_error(draw(tracking, options_.tracking_noise_mm),
                                       draw(tracking, options_.tracking_noise_mm),
                                       draw(tracking, options_.tracking_noise_mm));
  return eye_.hmd_to_eye.inverse() * in_eye + tracking_error;
}

}  // namespace ostnav
