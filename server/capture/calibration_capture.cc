#include "server/capture/calibration_capture.h"

#include "core/refused_input.h"
#include "core/sequence_file.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace ostnav::server {
namespace {

// F.igs.mha -> F-aligned.igs.mha (the hand-eye pairs as solved).
std::filesystem::path AlignedSequencePath(const std::filesystem::path& sequence_file) {
  std::string name = sequence_file.filename().string();
  const std::string suffix = ".igs.mha";
  if (name.size() > suffix.size() &&
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
    name.resize(name.size() - suffix.size());
  }
  name += "-aligned";
  name += suffix;
  return sequence_file.parent_path() / name;
}

// A landmark whose samples spread more than this was not held still on the point.
constexpr double kMaxLandmarkRmsMm = 1.0;
// Samples kept beyond the wanted OK poses (not-OK ones while the tool is hidden), so a capture
// left running with the tool out of view cannot grow without bound.
constexpr std::size_t kExtraSamples = 2000;
// A landmark capture keeps every sample (the detector needs them all) up to this many (about 10
// minutes at 60 Hz); beyond, the detector is still fed but the file holds no more.
constexpr std::size_t kMaxLandmarkSamples = 36000;
// Hand-eye: at most this many tracker samples are kept for the alignment in time (10 minutes at
// 60 Hz, about 16 MB). When the window is full the samples no camera sample can need are dropped;
// if every one is still needed (every camera sample kept: novelty off), the oldest quarter.
constexpr std::size_t kMaxTrackerHistory = 36000;
// Hand-eye: a camera sample reaches the capture at most this long after the tracker samples of
// its instant (its latency beyond the tracker's), so tracker samples this recent are kept for
// camera samples still to come.
constexpr double kCameraLatencyMarginS = 1.0;
// A surface needs at least as many points as ICP does.
constexpr int kMinSurfacePoints = 6;

// A landmark capture keeps OK samples too, so its skipped ones are counted, not subtracted.
int SkippedLandmarkSamples(const std::vector<TimedPose>& samples) {
  int skipped = 0;
  for (const TimedPose& sample : samples) skipped += sample.ok() ? 0 : 1;
  return skipped;
}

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
    case CaptureKind::kLandmarks:
      return "landmarks";
    case CaptureKind::kSurface:
      return "surface";
    case CaptureKind::kHandEye:
      return "hand-eye";
  }
  return "unknown";
}

std::optional<CaptureKind> CaptureKindFromString(std::string_view text) {
  for (CaptureKind kind : {CaptureKind::kPivot, CaptureKind::kAxis, CaptureKind::kPoints,
                           CaptureKind::kLandmarks, CaptureKind::kSurface, CaptureKind::kHandEye}) {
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
  if (spec_.kind == CaptureKind::kLandmarks && !spec_.tip_in_tool_mm) {
    throw std::invalid_argument("landmarks capture: the tip in the tool frame is needed");
  }
  if (spec_.kind == CaptureKind::kHandEye) {
    try {
      camera_name_ = TransformName(spec_.camera_tool, spec_.camera_frame).ToString();
    } catch (const TransformNameError& error) {
      throw std::invalid_argument(std::string("hand-eye capture: camera tool and camera frame: ") +
                                  error.what());
    }
  }
  if (spec_.novelty) novelty_.emplace(*spec_.novelty);
  if (spec_.kind == CaptureKind::kLandmarks) {
    landmark_detector_.emplace(*spec_.tip_in_tool_mm, spec_.landmark_options);
  }
}

void CalibrationCapture::OnFrame(const PublishedFrame& frame) {
  if (spec_.kind == CaptureKind::kHandEye) {
    // A pair at the camera's sample time: the tracker interpolated there, once it has a sample
    // at or after it (until then the pair waits for a later frame).
    if (!repository_) return;
    const TransformResult latest = repository_->Get(spec_.tool, spec_.reference, frame.time_s);
    if (latest.ok()) {
      std::lock_guard lock(mutex_);
      if ((tracker_history_.empty() ||
           tracker_history_.back().timestamp_s < latest.pose.timestamp_s) &&
          (taken_ < spec_.wanted_poses || TrackerStillNeeded(latest.pose.timestamp_s))) {
        if (tracker_history_.size() >= kMaxTrackerHistory) DropUnneededTrackerSamples();
        TimedPose sample = latest.pose;
        sample.covariance.reset();
        tracker_history_.push_back(sample);
      }
    }
    const TransformResult camera =
        repository_->Get(spec_.camera_tool, spec_.camera_frame, frame.time_s);
    if (camera.pose.timestamp_s <= 0) return;  // never seen, or no path
    {
      std::lock_guard lock(mutex_);
      if (last_camera_time_s_ && *last_camera_time_s_ == camera.pose.timestamp_s) return;
    }
    TimedPose tracker;
    if (camera.ok()) {
      if (latest.ok() && latest.pose.timestamp_s < camera.pose.timestamp_s) return;
      tracker = latest.ok()
                    ? repository_->GetAt(spec_.tool, spec_.reference, camera.pose.timestamp_s).pose
                    : latest.pose;
    } else {
      tracker = latest.pose;
    }
    tracker.timestamp_s = camera.pose.timestamp_s;
    AddPair(tracker, camera.pose);
    return;
  }
  if (const PublishedTransform* published = frame.Find(captured_name_)) {
    AddSample(published->pose);
  } else if (repository_) {
    AddSample(repository_->Get(spec_.tool, spec_.reference, frame.time_s).pose);
  }
}

// The offset searched and twice the gap interpolated across (as the recent samples show it): the
// alignment brackets each camera time plus any offset searched by tracker samples this close.
double CalibrationCapture::TrackerReachS() const {
  const calibration::HandEyeTimeOffsetOptions& o = spec_.hand_eye_time_offset_options;
  constexpr std::size_t kRecent = 64;
  const std::span<const TimedPose> history(tracker_history_);
  const std::span<const TimedPose> recent =
      history.last(std::min<std::size_t>(kRecent, history.size()));
  return o.max_offset_s + 2 * calibration::TrackerMaxGapS(recent, o);
}

// After the last pair, the tracker samples up to the latest offset searched after it still count.
bool CalibrationCapture::TrackerStillNeeded(double time_s) const {
  return last_camera_time_s_ && time_s <= *last_camera_time_s_ + TrackerReachS();
}

// Keeps the tracker samples within reach of a kept pair whose both sides are OK (the only ones
// Finish aligns) and those recent enough for camera samples still to come; drops the rest.
void CalibrationCapture::DropUnneededTrackerSamples() {
  const double reach_s = TrackerReachS();
  double still_to_come_s = tracker_history_.back().timestamp_s - kCameraLatencyMarginS;
  if (last_camera_time_s_) still_to_come_s = std::min(still_to_come_s, *last_camera_time_s_);
  std::vector<double> pair_times;  // sorted: pairs are kept in time order
  for (std::size_t i = 0; i < samples_.size() && i < camera_samples_.size(); ++i) {
    if (samples_[i].ok() && camera_samples_[i].ok()) {
      pair_times.push_back(camera_samples_[i].timestamp_s);
    }
  }
  std::size_t next_pair = 0;
  std::vector<TimedPose> kept;
  for (const TimedPose& sample : tracker_history_) {
    const double t = sample.timestamp_s;
    while (next_pair < pair_times.size() && pair_times[next_pair] + reach_s < t) ++next_pair;
    const bool near_a_pair = next_pair < pair_times.size() && pair_times[next_pair] - reach_s <= t;
    if (near_a_pair || t >= still_to_come_s - reach_s) kept.push_back(sample);
  }
  if (kept.size() >= kMaxTrackerHistory) {
    kept.erase(kept.begin(), kept.begin() + static_cast<std::ptrdiff_t>(kMaxTrackerHistory / 4));
  }
  tracker_history_ = std::move(kept);
}

void CalibrationCapture::AddSample(const TimedPose& tool_to_reference) {
  std::lock_guard lock(mutex_);
  if (taken_ >= spec_.wanted_poses) return;
  if (!samples_.empty() && samples_.back().timestamp_s == tool_to_reference.timestamp_s) return;
  if (landmark_detector_) {
    if (samples_.size() < kMaxLandmarkSamples) samples_.push_back(tool_to_reference);
    if (landmark_detector_->Add(tool_to_reference)) ++taken_;
    return;
  }
  const bool ok = tool_to_reference.ok();
  if (ok && novelty_ && !novelty_->Accept(tool_to_reference)) {
    ++redundant_;
    return;
  }
  if (!ok && samples_.size() >= static_cast<std::size_t>(spec_.wanted_poses) + kExtraSamples) {
    return;
  }
  samples_.push_back(tool_to_reference);
  if (ok) ++taken_;
}

void CalibrationCapture::AddPair(const TimedPose& tool_to_reference,
                                 const TimedPose& tags_to_camera) {
  std::lock_guard lock(mutex_);
  if (taken_ >= spec_.wanted_poses) return;
  if (last_camera_time_s_ && *last_camera_time_s_ == tags_to_camera.timestamp_s) return;
  last_camera_time_s_ = tags_to_camera.timestamp_s;
  const bool ok = tool_to_reference.ok() && tags_to_camera.ok();
  if (ok && novelty_ && !novelty_->Accept(tool_to_reference)) {
    ++redundant_;
    return;
  }
  if (!ok && samples_.size() >= static_cast<std::size_t>(spec_.wanted_poses) + kExtraSamples) {
    return;
  }
  TimedPose tracker = tool_to_reference;
  // A pair counts only when both sides are OK; the tracker's side carries the pair's status.
  if (!ok && tracker.ok()) tracker.status = tags_to_camera.status;
  samples_.push_back(tracker);
  camera_samples_.push_back(tags_to_camera);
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
    progress.redundant = redundant_;
    progress.tracker_samples = tracker_history_.size();
    progress.skipped = static_cast<int>(samples_.size()) - taken_;
    if (landmark_detector_) {
      progress.landmarks = landmark_detector_->landmarks();
      progress.skipped = SkippedLandmarkSamples(samples_);
    }
  }
  if (!rotations.empty()) progress.rotation_spread_deg = calibration::RotationSpreadDeg(rotations);
  progress.position_rms_mm = PositionRms(origins, nullptr);
  return progress;
}

CaptureResult CalibrationCapture::Finish() const {
  std::vector<TimedPose> samples;
  std::vector<TimedPose> camera_samples;
  std::vector<TimedPose> tracker_history;
  CaptureResult result;
  result.spec = spec_;
  {
    std::lock_guard lock(mutex_);
    samples = samples_;
    camera_samples = camera_samples_;
    tracker_history = tracker_history_;
    result.taken = taken_;
    result.redundant = redundant_;
    result.skipped = static_cast<int>(samples_.size()) - taken_;
    if (landmark_detector_) {
      result.landmarks = landmark_detector_->landmarks();
      result.skipped = SkippedLandmarkSamples(samples_);
    }
  }

  if (!spec_.sequence_file.empty()) {
    Sequence sequence;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      SequenceFrame frame;
      frame.timestamp_s = samples[i].timestamp_s;
      frame.frame_number = static_cast<std::int64_t>(i);
      frame.transforms.push_back(
          {captured_name_, samples[i].transform.matrix(), samples[i].status});
      if (i < camera_samples.size()) {
        frame.transforms.push_back(
            {camera_name_, camera_samples[i].transform.matrix(), camera_samples[i].status});
      }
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
    case CaptureKind::kLandmarks: {
      if (result.landmarks.empty()) {
        std::string reason = "landmarks capture: no landmark was found in the poses of ";
        reason += captured_name_;
        reason +=
            ": hold the tip still in each divot for a second while rocking the shaft "
            "(at least 3 cm)";
        throw RefusedInput(reason);
      }
      result.acceptable = false;  // registration input, not a calibration
      break;
    }
    case CaptureKind::kSurface: {
      for (const TimedPose& sample : samples) {
        if (sample.ok()) result.surface_points_mm.push_back(sample.transform.translation());
      }
      if (static_cast<int>(result.surface_points_mm.size()) < kMinSurfacePoints) {
        std::ostringstream reason;
        reason << "surface capture: " << result.surface_points_mm.size() << " points of "
               << captured_name_ << " were taken (at least " << kMinSurfacePoints
               << "): sweep the tip over the surface";
        throw RefusedInput(reason.str());
      }
      result.acceptable = false;  // registration input, not a calibration
      break;
    }
    case CaptureKind::kHandEye: {
      std::vector<TimedPose> camera_ok;
      std::vector<TimedPose> tracker_ok;  // as paired at the camera's stamps
      for (std::size_t i = 0; i < samples.size() && i < camera_samples.size(); ++i) {
        if (samples[i].ok() && camera_samples[i].ok()) {
          camera_ok.push_back(camera_samples[i]);
          tracker_ok.push_back(samples[i]);
        }
      }
      std::vector<calibration::HandEyePose> pairs;
      if (spec_.hand_eye_align_time) {
        result.hand_eye_time_offset = calibration::EstimateHandEyeTimeOffset(
            tracker_history, camera_ok, spec_.hand_eye_time_offset_options);
        Sequence aligned;
        for (const TimedPose& camera : camera_ok) {
          const std::optional<Rigid3> tracker = calibration::InterpolateTimedPose(
              tracker_history, camera.timestamp_s + result.hand_eye_time_offset->offset_s,
              result.hand_eye_time_offset->max_gap_s);
          if (!tracker) continue;
          pairs.push_back({*tracker, camera.transform});
          SequenceFrame frame;
          frame.timestamp_s = camera.timestamp_s;
          frame.frame_number = static_cast<std::int64_t>(aligned.frames.size());
          frame.transforms.push_back({captured_name_, tracker->matrix(), PoseStatus::kOk});
          frame.transforms.push_back({camera_name_, camera.transform.matrix(), PoseStatus::kOk});
          aligned.frames.push_back(std::move(frame));
        }
        if (!spec_.sequence_file.empty()) {
          result.aligned_sequence_file = AlignedSequencePath(spec_.sequence_file);
          WriteSequenceFile(result.aligned_sequence_file, aligned);
        }
      } else {
        for (std::size_t i = 0; i < camera_ok.size(); ++i)
          pairs.push_back({tracker_ok[i].transform, camera_ok[i].transform});
      }
      result.hand_eye = calibration::CalibrateHandEye(pairs, spec_.hand_eye_options);
      result.transform_name = TransformName(spec_.camera_frame, spec_.reference).ToString();
      result.transform = result.hand_eye->camera_to_tracker;
      result.second_transform_name = TransformName(spec_.camera_tool, spec_.tool).ToString();
      result.second_transform = result.hand_eye->tags_to_markers;
      // CalibrateHandEye refuses degenerate motion; more than a fifth of the pairs outliers says
      // the two sides do not describe one rigid body; residuals beyond the absolute limits say
      // the pairs are too noisy (or too far apart in time) for a calibration to trust.
      const calibration::HandEyeResult& solved = *result.hand_eye;
      const int usable = static_cast<int>(pairs.size());
      std::ostringstream reason;
      if (solved.outlier_count * 5 > usable) {
        reason << solved.outlier_count << " of " << usable
               << " pose pairs are outliers (at most a fifth): the tags may not be rigid on the "
                  "markers, or one side is wrong";
      } else if (solved.translation_rms_mm > spec_.hand_eye_max_translation_rms_mm) {
        reason << "the translation residuals are " << solved.translation_rms_mm
               << " mm RMS (at most " << spec_.hand_eye_max_translation_rms_mm
               << " mm): the poses are too noisy; move slowly, closer to the camera";
      } else if (solved.rotation_rms_deg > spec_.hand_eye_max_rotation_rms_deg) {
        reason << "the rotation residuals are " << solved.rotation_rms_deg << " deg RMS (at most "
               << spec_.hand_eye_max_rotation_rms_deg
               << " deg): the poses are too noisy; move slowly, closer to the camera";
      }
      result.quality_reason = reason.str();
      result.acceptable = result.quality_reason.empty();
      result.quality = result.acceptable ? "good" : "poor";
      break;
    }
  }
  return result;
}

}  // namespace ostnav::server
