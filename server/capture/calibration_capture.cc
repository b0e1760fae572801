#include "server/capture/calibration_capture.h"

#include "core/refused_input.h"
#include "core/sequence_file.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace ostnav::server {
namespace {

// A landmark whose samples spread more than this was not held still on the point.
constexpr double kMaxLandmarkRmsMm = 1.0;
// Samples kept beyond the wanted OK poses (not-OK ones while the tool is hidden), so a capture
// left running with the tool out of view cannot grow without bound.
constexpr std::size_t kExtraSamples = 2000;

double PositionRms(const std::vector<Eigen::Vector3d>& points, Eigen::Vector3d* mean_out) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  if (!points.empty()) mean /= static_cast<double>(points.size());
  double sum = 0;
  for (const auto& p : points) sum += (p - mean).squaredNorm();
  if (mean_out) *mean_out = mean;
  return points.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(points.size()));
}

}  // namespace

const char* ToString(CaptureKind kind) {
  switch (kind) {
    case CaptureKind::kPivot:
      return "pivot";
    case CaptureKind::kAxis:
      return "axis";
    case CaptureKind::kPoints:
      return "points";
  }
  return "unknown";
}

std::optional<CaptureKind> CaptureKindFromString(std::string_view text) {
  for (CaptureKind kind : {CaptureKind::kPivot, CaptureKind::kAxis, CaptureKind::kPoints}) {
    if (text == ToString(kind)) return kind;
  }
  return std::nullopt;
}

CalibrationCapture::CalibrationCapture(CaptureSpec spec, const TransformRepository* repository)
    : spec_(std::move(spec)), repository_(repository) {
  try {
    captured_name_ = spec_.CapturedName();
  } catch (const TransformNameError& error) {
    throw std::invalid_argument(std::string("capture: tool and reference: ") + error.what());
  }
  if (spec_.wanted_poses < 1) throw std::invalid_argument("capture: wanted poses must be >= 1");
  if (spec_.kind == CaptureKind::kAxis && !spec_.tip_in_tool_mm) {
    throw std::invalid_argument("axis capture: the tip in the tool frame is needed");
  }
}

void CalibrationCapture::OnFrame(const PublishedFrame& frame) {
  if (const PublishedTransform* published = frame.Find(captured_name_)) {
    AddSample(published->pose);
  } else if (repository_) {
    AddSample(repository_->Get(spec_.tool, spec_.reference, frame.time_s).pose);
  }
}

void CalibrationCapture::AddSample(const TimedPose& tool_to_reference) {
  std::lock_guard lock(mutex_);
  if (taken_ >= spec_.wanted_poses) return;
  if (!samples_.empty() && samples_.back().timestamp_s == tool_to_reference.timestamp_s) return;
  const bool ok = tool_to_reference.ok();
  if (!ok && samples_.size() >= static_cast<std::size_t>(spec_.wanted_poses) + kExtraSamples) {
    return;
  }
  samples_.push_back(tool_to_reference);
  if (ok) ++taken_;
}

CaptureProgress CalibrationCapture::Progress() const {
  std::vector<Eigen::Matrix3d> rotations;
  std::vector<Eigen::Vector3d> origins;
  CaptureProgress progress;
  progress.spec = spec_;
  {
    std::lock_guard lock(mutex_);
    for (const TimedPose& sample : samples_) {
      if (!sample.ok()) continue;
      rotations.push_back(sample.transform.linear());
      origins.push_back(sample.transform.translation());
    }
    progress.taken = taken_;
    progress.skipped = static_cast<int>(samples_.size()) - taken_;
  }
  if (!rotations.empty()) progress.rotation_spread_deg = calibration::RotationSpreadDeg(rotations);
  progress.position_rms_mm = PositionRms(origins, nullptr);
  return progress;
}

CaptureResult CalibrationCapture::Finish() const {
  std::vector<TimedPose> samples;
  CaptureResult result;
  result.spec = spec_;
  {
    std::lock_guard lock(mutex_);
    samples = samples_;
    result.taken = taken_;
    result.skipped = static_cast<int>(samples_.size()) - taken_;
  }

  if (!spec_.sequence_file.empty()) {
    Sequence sequence;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      SequenceFrame frame;
      frame.timestamp_s = samples[i].timestamp_s;
      frame.frame_number = static_cast<std::int64_t>(i);
      frame.transforms.push_back(
          {captured_name_, samples[i].transform.matrix(), samples[i].status});
      sequence.frames.push_back(std::move(frame));
    }
    WriteSequenceFile(spec_.sequence_file, sequence);
  }

  const std::string tip_frame = spec_.tool + "Tip";
  switch (spec_.kind) {
    case CaptureKind::kPivot: {
      result.pivot = calibration::CalibratePivot(samples);
      result.transform_name = TransformName(tip_frame, spec_.tool).ToString();
      result.transform = calibration::TipToToolFromPivot(result.pivot->tip_in_tool_mm);
      result.acceptable = result.pivot->confident();
      result.quality = result.acceptable ? "good" : "poor";
      result.quality_reason = result.pivot->quality_reason;
      break;
    }
    case CaptureKind::kAxis: {
      result.axis = calibration::CalibrateAxis(samples);
      result.axis_towards_markers =
          calibration::ShaftTowardsMarkers(result.axis->shaft_in_tool, *spec_.tip_in_tool_mm);
      result.transform_name = TransformName(tip_frame, spec_.tool).ToString();
      result.transform = calibration::TipToToolFromPivotAndAxis(*spec_.tip_in_tool_mm,
                                                                result.axis_towards_markers);
      result.acceptable = true;  // CalibrateAxis refuses what it cannot trust
      break;
    }
    case CaptureKind::kPoints: {
      std::vector<Eigen::Vector3d> origins;
      for (const TimedPose& sample : samples) {
        if (sample.ok()) origins.push_back(sample.transform.translation());
      }
      if (origins.empty()) {
        std::string reason = "points capture: no OK pose of ";
        reason += captured_name_;
        reason += " was taken";
        throw RefusedInput(reason);
      }
      result.point_rms_mm = PositionRms(origins, &result.point_in_reference_mm);
      if (result.point_rms_mm > kMaxLandmarkRmsMm) {
        std::ostringstream reason;
        reason << "points capture: the samples of " << captured_name_ << " spread "
               << result.point_rms_mm << " mm RMS (at most " << kMaxLandmarkRmsMm
               << " mm): hold the tip still on the landmark";
        throw RefusedInput(reason.str());
      }
      result.acceptable = false;  // a landmark is registration input, not a calibration
      break;
    }
  }
  return result;
}

}  // namespace ostnav::server
