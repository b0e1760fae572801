#include "hmd_client/live_transforms.h"

#include "core/clock.h"
#include "core/logging.h"

#include <algorithm>

namespace ostnav::hmd {

void PrepareRepository(const SceneConfig& config, TransformRepository& repository) {
  for (const LiveTransformConfig& live : config.live) {
    repository.DeclareLive(live.name, live.max_age_s, 64);
  }
  // A static transform is taken as exact: the registration's own error enters the uncertainty
  // halo as its predicted TRE (hmd_client/scene_frame.h), so a zero covariance here lets the live
  // poses' covariances propagate through the chain instead of making it "unknown".
  for (const StaticTransformConfig& fixed : config.statics) {
    repository.SetStatic(fixed.name, fixed.transform, PoseCovariance::Zero());
  }
}

LiveTransformFeed::LiveTransformFeed(const SceneConfig& config) {
  for (const LiveTransformConfig& live : config.live) seen_[live.name] = Seen{};
}

int LiveTransformFeed::Update(const igtl::TransformClient& client,
                              TransformRepository& repository) {
  int entered = 0;
  for (auto& [name, seen] : seen_) {
    const std::optional<igtl::LatestTransform> latest = client.Latest(name);
    if (!latest || latest->count == seen.count || latest->received_s <= seen.received_s) continue;
    TimedPose sample;
    sample.timestamp_s = latest->received_s;
    sample.status = latest->transform.status;
    try {
      sample.transform = FromMatrix(latest->transform.from_to_to);
    } catch (const GeometryError& e) {
      OSTNAV_LOG_WARNING("live transform " << name
                                           << " is not rigid, shown as INVALID: " << e.what());
      sample.transform = Rigid3::Identity();
      sample.status = PoseStatus::kInvalid;
    }
    repository.UpdateLive(name, sample);
    seen.count = latest->count;
    seen.received_s = latest->received_s;
    seen.measured_unix_s = latest->transform.timestamp != 0
                               ? FromIgtlTimestamp(latest->transform.timestamp)
                               : UnixSecondsFromProcessSeconds(latest->received_s);
    ++entered;
  }
  return entered;
}

std::vector<LiveTransformFeed::Sample> LiveTransformFeed::Take(
    const igtl::TransformClient& client) {
  std::vector<Sample> samples;
  for (auto& [name, seen] : seen_) {
    const std::optional<igtl::LatestTransform> latest = client.Latest(name);
    if (!latest || latest->count == seen.count || latest->received_s <= seen.received_s) continue;
    Sample sample;
    sample.name = name;
    sample.received_s = latest->received_s;
    sample.measured.status = latest->transform.status;
    try {
      sample.measured.transform = FromMatrix(latest->transform.from_to_to);
    } catch (const GeometryError& e) {
      OSTNAV_LOG_WARNING("live transform " << name
                                           << " is not rigid, shown as INVALID: " << e.what());
      sample.measured.transform = Rigid3::Identity();
      sample.measured.status = PoseStatus::kInvalid;
    }
    seen.measured_unix_s = latest->transform.timestamp != 0
                               ? FromIgtlTimestamp(latest->transform.timestamp)
                               : UnixSecondsFromProcessSeconds(latest->received_s);
    sample.measured.timestamp_s =
        std::min(ProcessSecondsFromUnixSeconds(seen.measured_unix_s), latest->received_s);
    seen.count = latest->count;
    seen.received_s = latest->received_s;
    samples.push_back(std::move(sample));
  }
  return samples;
}

std::optional<double> LiveTransformFeed::OldestMeasurementAge(double now_s) const {
  std::optional<double> oldest;
  for (const auto& [name, seen] : seen_) {
    if (seen.count == 0) continue;
    oldest = oldest ? std::min(*oldest, seen.measured_unix_s) : seen.measured_unix_s;
  }
  if (!oldest) return std::nullopt;
  return UnixSecondsFromProcessSeconds(now_s) - *oldest;
}

}  // namespace ostnav::hmd
