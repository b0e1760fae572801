#pragma once
// The fusion point: where the samples of one tool seen by several sources (the NDI tracker and
// AprilTag cameras) become one live transform, fused by covariance, before they enter the
// transform repository. The tracking server routes every device sample through here.
//
// Two kinds of live transform come out:
//  - pass-through: a device's live transform that no "fusion" entry of the config names goes in
//    unchanged under its own name (today's behaviour); two devices feeding one such transform
//    (or its inverse) are refused.
//  - fused: a config "fusion" entry (core/device_set_config.h) names an output, say
//    ReferenceToTracker, and its sources, say Polaris's ReferenceToTracker and CamA's
//    ReferenceTagsToCamA. Each source sample is brought to the output's frames through the
//    static calibrations of the repository, looked up per sample (so a calibration saved while
//    the server runs is used at once):
//        reference_to_tracker = cam_a_to_tracker * reference_tags_to_cam_a * reference_to_tags
//    with its covariance carried along (core/pose_covariance.h; a static calibration adds its
//    covariance when it has one). The sources are not live transforms of their own in the
//    repository (they would close a cycle with the output). Check() refuses, at start, a source
//    whose frames have no path of static calibrations to the output's frames.
//
// Fusing (every new source sample gives one output sample):
//  - Times: each source's newest sample is used while it is within that source's validity
//    window of the newest sample of any source; the output is stamped with the newest time used.
//    Older samples are not moved in time; instead their covariance grows by the motion they
//    missed, (age * v)(age * v)^T with v the output's smoothed velocity (a tangent of SE(3) per
//    second), so a lagging source weighs less along the direction of motion and a still tool is
//    fused at full weight.
//  - The OK samples with a covariance are fused in information form on SE(3)
//    (server/devices/camera/pose_fusion.h); the output's covariance is the fused one. One source
//    seen: its pose, status and covariance. None OK: the newest non-OK report within its window
//    (OUT_OF_VOLUME keeps saying so) or MISSING. A sample without a covariance cannot be weighed
//    against the others: it is used (without a covariance) only when no OK sample has one.
//  - Handover: when the set of sources seen changes, the output would jump by the difference
//    between the two sets' estimates: their noise, plus any disagreement of the calibrations
//    (a hand-eye error shows as a step). Instead the previous output, carried forward to now by
//    the output's velocity, and the new set's estimate differ by an offset h, applied as a left
//    correction Exp(h d(t)) that decays as d(t) = exp(-t / handover_s): the output stays
//    continuous and eases to the new set's own estimate within a few handover_s, and its
//    covariance grows by (h d)(h d)^T meanwhile (it is that far off the new set's estimate).
//    handover_s 0 switches at once.
//
//   Fusion fusion(config.fusion);
//   fusion.AddSource("Polaris", polaris.LiveTransforms());   // throws FusionError on a clash
//   fusion.AddSource("CamA", cam_a.LiveTransforms());
//   for (auto& spec : fusion.Outputs()) repository.DeclareLive(spec.name, spec.validity_window_s);
//   fusion.Check(repository);                                 // paths of the fused sources
//   if (auto out = fusion.Fuse("CamA", sample, repository)) repository.UpdateLive(out->...);
//
// Not thread safe: the tracking server calls it under its frame lock.

#include "core/device_set_config.h"
#include "core/pose_covariance.h"
#include "core/transform_repository.h"
#include "server/devices/device.h"

#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ostnav::server {

class FusionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Fusion {
 public:
  explicit Fusion(std::vector<FusionConfig> fused = {});

  // Registers the live transforms `device` feeds. Throws FusionError naming the transform and
  // both devices when another device already feeds a pass-through transform (or its inverse),
  // when a pass-through transform is a fused output's name, and when a name is not a FromToTo
  // transform name.
  void AddSource(const std::string& device, const std::vector<LiveTransformSpec>& transforms);

  // After every AddSource, with the outputs declared live in `repository` and its calibrations
  // loaded. Throws FusionError naming "fusion[i].sources[j]" and the reason when a configured
  // source is not fed by its device (listing what the device feeds), or when its frames have
  // no path of static calibrations to the output's frames (naming the frames it could not
  // connect).
  void Check(const TransformRepository& repository) const;

  // Every live output, with the validity window to declare it with: pass-through transforms in
  // AddSource order, then the fused outputs (window: the longest of their sources').
  std::vector<LiveTransformSpec> Outputs() const;
  // The device(s) feeding `transform` ("Polaris", or "Polaris, CamA"), or empty.
  std::string SourceOf(const std::string& transform) const;
  // The output `device`'s `transform` goes into, or empty when it feeds nothing.
  std::string OutputOf(const std::string& device, const std::string& transform) const;

  // The output sample for `sample` from `device`: the sample itself for a pass-through, the
  // fused pose for a fused output (stamped strictly after the previous one), or nullopt when a
  // fused source's sample cannot be used now (its calibration path is gone). Throws FusionError
  // if `device` does not feed that transform.
  std::optional<LiveSample> Fuse(const std::string& device, const LiveSample& sample,
                                 const TransformRepository& repository);

 private:
  struct Source {
    std::string device;
    TransformName transform{"Body", "Camera"};  // as the device names it
    double validity_window_s = 0;
    bool fed = false;                 // a device declared it
    std::optional<TimedPose> latest;  // in the output's frames
  };
  struct Output {
    FusionConfig config;
    std::vector<Source> sources;
    double last_time_s = -1e300;
    std::optional<Rigid3> last_output;  // the previous OK output (with its handover correction)
    std::vector<bool> last_seen;        // which sources made it
    PoseTangent handover_offset = PoseTangent::Zero();
    double handover_start_s = 0;
    PoseTangent velocity = PoseTangent::Zero();  // smoothed, per second, of the output
  };

  std::optional<TimedPose> ToOutputFrames(const Output& output, const Source& source,
                                          const TimedPose& pose,
                                          const TransformRepository& repository) const;
  TimedPose FuseOutput(Output& output);

  std::vector<Output> fused_;
  std::map<std::string, std::pair<std::size_t, std::size_t>> fused_source_;  // device/transform
  std::vector<LiveTransformSpec> pass_through_;
  std::map<std::string, std::string> pass_through_device_;  // transform (and inverse) -> device
  std::map<std::string, std::vector<std::string>> device_feeds_;  // for Check's messages
};

}  // namespace ostnav::server
