#pragma once
// The fusion point: where the samples of a tool seen by several sources (the NDI tracker and the
// AprilTag cameras, later) would be fused into one pose before they enter the transform
// repository (information form on SE(3), handover when one source loses line of sight).
//
// Today every live transform has exactly one source: AddSource refuses a second device feeding
// the same transform (in either direction), and Fuse passes the sample through unchanged. The
// tracking server already routes every sample through here, so fusion drops in at one place.
//
//   Fusion fusion;
//   fusion.AddSource("Polaris", polaris.LiveTransforms());   // throws FusionError on a clash
//   repository.UpdateLive(sample.transform_name, fusion.Fuse("Polaris", sample));

#include "server/devices/device.h"

#include <map>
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
  // Registers the live transforms `device` feeds. Throws FusionError naming the transform and
  // both devices when another device already feeds it (or its inverse), and when a name is not
  // a FromToTo transform name.
  void AddSource(const std::string& device, const std::vector<LiveTransformSpec>& transforms);

  // The pose to store for `sample` from `device`: for now the sample's own pose (one source per
  // transform). Throws FusionError if `device` does not feed that transform.
  TimedPose Fuse(const std::string& device, const LiveSample& sample) const;

  // Every fused output, with the validity window to declare it with (in AddSource order).
  const std::vector<LiveTransformSpec>& Outputs() const { return outputs_; }
  // The device that feeds `transform`, or empty.
  std::string SourceOf(const std::string& transform) const;

 private:
  std::vector<LiveTransformSpec> outputs_;
  std::map<std::string, std::string> source_;  // transform name (and its inverse) -> device
};

}  // namespace ostnav::server
