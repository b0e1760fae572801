#pragma once
// What the tracking server publishes: after every device frame (and on every watchdog tick when
// no frame came), each configured transform as the repository computes it at that instant. The
// OpenIGTLink server, the recorder and the calibration captures all consume these frames through
// the FrameBus (server/frame_bus.h), so they see exactly the same poses and statuses.

#include "core/timed_pose.h"

#include <cstdint>
#include <string>
#include <vector>

namespace ostnav::server {

struct PublishedTransform {
  std::string name;    // FromToTo, as configured in "publish": "StylusTipToReference"
  TimedPose pose;      // status MISSING (never a stale OK) when a part is stale or lost
  std::string reason;  // why the status is not OK; empty when OK
};

struct PublishedFrame {
  std::uint64_t sequence = 0;                  // increases by one per frame published
  double time_s = 0;                           // when it was computed (process clock, core/clock.h)
  std::string trigger;                         // the device whose frame caused it, or "watchdog"
  std::vector<PublishedTransform> transforms;  // in the configured publish order

  // The transform named `name`, or nullptr.
  const PublishedTransform* Find(const std::string& name) const;
};

}  // namespace ostnav::server
