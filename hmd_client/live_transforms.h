#pragma once
// The client's transform repository, filled from the scene file (static transforms) and from the
// server (live transforms received over OpenIGTLink, igtl/transform_client.h).
//
// A live sample enters the repository with the time it was received on this machine's process
// clock, so "stale" is judged on one clock; the server's own timestamp (when the tracker
// measured it) is kept apart to report the pose age at display.

#include "core/transform_repository.h"
#include "hmd_client/scene_config.h"
#include "igtl/transform_client.h"

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace ostnav::hmd {

// Declares every live transform of `config` (with its maximum age) and sets every static one
// (with a zero covariance: see the .cc).
// Throws TransformRepositoryError (a name used twice, a cycle).
void PrepareRepository(const SceneConfig& config, TransformRepository& repository);

class LiveTransformFeed {
 public:
  explicit LiveTransformFeed(const SceneConfig& config);

  // Copies every transform that arrived since the last call from `client` into `repository`.
  // A matrix that is not rigid enters as INVALID (never drawn). Returns how many samples entered.
  int Update(const igtl::TransformClient& client, TransformRepository& repository);

  // The transforms that arrived since the last call, each stamped with its measurement time on
  // this machine's process clock (the server's timestamp converted; never later than its
  // arrival, and the arrival time when the server sent none), for prediction
  // (hmd_client/frame_pipeline.h). A matrix that is not rigid comes as INVALID.
  struct Sample {
    std::string name;
    TimedPose measured;
    double received_s = 0;  // process clock
  };
  std::vector<Sample> Take(const igtl::TransformClient& client);

  // Age (s) at `now_s` (process clock) of the oldest live measurement in use, from the server's
  // timestamps (OpenIGTLink 32.32, Unix time); nullopt before anything arrived.
  std::optional<double> OldestMeasurementAge(double now_s) const;

 private:
  struct Seen {
    std::uint64_t count = 0;
    double received_s = -1;
    double measured_unix_s = 0;
  };
  std::map<std::string, Seen> seen_;  // by live transform name
};

}  // namespace ostnav::hmd
