#pragma once
// The transform repository: one place that knows every frame and every transform between them,
// and answers "where is A in B?" for any connected pair, honestly about time and status.
//
// Frames are the nodes of a forest; each named transform AToB is an edge that can be walked
// either way (inverted as needed). AToB and BToA are the same edge. A definition that would close
// a cycle is refused, so the path between two frames is unique.
//
// Two kinds of edge:
//  - static: a calibration or registration, set by SetStatic (or LoadStatic), always OK;
//  - live: a tracked pose, DeclareLive'd with a validity window, then fed by UpdateLive with a
//    bounded history (ring buffer). A live transform whose latest sample is older than its window
//    at `now` is MISSING ("stale"), never OK.
//
// Get(from, to, now) composes the latest samples; GetAt(from, to, time) interpolates each live
// part at `time` (slerp for rotation, linear for translation) and refuses to extrapolate or to
// bridge a gap wider than max_interpolation_gap_s. Every result carries the composed pose, the
// combined status, the oldest timestamp of its live parts, the propagated covariance (when every
// part has one; see core/pose_covariance.h), the frames it passed and, when not OK, the reason.
//
// Thread safety: any number of concurrent readers and one writer per live transform. Structure
// changes (DeclareLive, SetStatic, LoadStatic) take an exclusive lock; UpdateLive and the reads
// share the structure lock and hold only a short per-edge lock while copying samples.

#include "core/timed_pose.h"
#include "core/transform_name.h"

#include <cstddef>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <shared_mutex>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace ostnav {

class TransformRepositoryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TransformRepositoryOptions {
  // PLUS's MaxAllowedTimeDifference: bracketing samples further apart than this are not bridged.
  double max_interpolation_gap_s = 0.5;
  // A warning is logged when the bracketing rotations differ by more than this (as PLUS).
  double interpolation_warning_deg = 10.0;
  // History per live transform unless DeclareLive says otherwise: 2.5 s at 400 Hz.
  std::size_t default_history_samples = 1024;
};

struct TransformResult {
  TimedPose pose;                   // from_to_to, its status, timestamp and covariance
  std::vector<std::string> frames;  // the frames passed, from `from` to `to` (for logs)
  std::string reason;               // why the status is not OK; empty when OK

  bool ok() const { return pose.ok(); }
  std::string PathText() const;  // "StylusTip -> Stylus -> Tracker"
};

class TransformRepository {
 public:
  explicit TransformRepository(TransformRepositoryOptions options = {});
  ~TransformRepository();
  TransformRepository(const TransformRepository&) = delete;
  TransformRepository& operator=(const TransformRepository&) = delete;

  // Defines or replaces a static transform. Setting BToA where AToB is static stores the inverse.
  // Throws TransformRepositoryError if the name is not FromToTo, the edge is live, the transform
  // is not finite and rigid, the covariance is not valid, or a new edge would close a cycle.
  void SetStatic(std::string_view name, const Rigid3& transform,
                 const std::optional<PoseCovariance>& covariance = std::nullopt);

  // Declares a live transform. history_samples 0 means options.default_history_samples.
  // Throws if it already exists (static or live), the window is not positive and finite, the
  // history is shorter than 2 samples, or it would close a cycle.
  void DeclareLive(std::string_view name, double validity_window_s,
                   std::size_t history_samples = 0);

  // Appends a sample (one writer per live transform). Updating BToA where AToB is live stores the
  // inverse. Throws if the transform is not declared live, the sample's transform is not finite
  // and rigid, its covariance is not valid, or its timestamp does not increase.
  void UpdateLive(std::string_view name, const TimedPose& sample);

  // from_to_to from the latest samples, judged at `now` (process clock, core/clock.h). The
  // timestamp is the oldest sample time of the live parts (`now` for a path of statics only). A
  // live part older than its validity window at `now`, or never updated, makes the result MISSING;
  // no path (or an unknown frame) makes it INVALID; `reason` says which and why.
  TransformResult Get(std::string_view from, std::string_view to, double now) const;
  TransformResult Get(const TransformName& name, double now) const {
    return Get(name.from(), name.to(), now);
  }
  // from_to_to with each live part interpolated at `time_s` (the result's timestamp). A part is
  // MISSING when `time_s` is outside its history or its bracketing samples are further apart than
  // max_interpolation_gap_s; the status of an interpolated part combines both samples'.
  TransformResult GetAt(std::string_view from, std::string_view to, double time_s) const;

  // Writes every static transform as JSON through WriteFileAtomically (the previous file is kept
  // as path.N). `source` is a free note (wizard, operator, data set).
  void SaveStatic(const std::filesystem::path& path, std::string_view source) const;
  // Reads a file written by SaveStatic and sets every transform in it, all or nothing. Throws
  // TransformRepositoryError naming the file, the transform and the reason.
  void LoadStatic(const std::filesystem::path& path);

  std::vector<std::string> Frames() const;  // sorted
  std::vector<std::string> Names() const;   // as defined, sorted
  std::string Describe() const;             // one line per transform, for logs

 private:
  struct Edge;
  struct Link {
    Edge* edge;
    bool forward;  // walking from edge->name.from() to edge->name.to()
    std::string other_frame;
  };
  enum class Mode { kLatest, kAtTime };

  TransformResult Compose(std::string_view from, std::string_view to, Mode mode,
                          double time_s) const;
  // Frames and links from `from` to `to`; false if there is none. Caller holds structure_mutex_.
  bool FindPath(std::string_view from, std::string_view to, std::vector<std::string>* frames,
                std::vector<const Link*>* links) const;
  // The edge named `name` or its inverse, and whether `name` is its own direction.
  Edge* FindEdge(const TransformName& name, bool* same_direction) const;
  void AddEdge(std::unique_ptr<Edge> edge);
  void SetStaticLocked(const TransformName& name, const Rigid3& transform,
                       const std::optional<PoseCovariance>& covariance);

  TransformRepositoryOptions options_;
  mutable std::shared_mutex structure_mutex_;
  std::map<std::string, std::unique_ptr<Edge>, std::less<>> edges_;  // by defined name
  std::map<std::string, std::vector<Link>, std::less<>> links_;      // by frame
};

}  // namespace ostnav
