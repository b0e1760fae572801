#include "server/fusion.h"

#include "core/clock.h"
#include "core/transform_name.h"
#include "server/devices/camera/pose_fusion.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <optional>

namespace ostnav::server {
namespace {

// Time constant of the output's velocity estimate (for the covariance of older samples): long
// enough to average the noise of a few frames, short enough to follow a hand's motion.
constexpr double kVelocitySmoothingS = 0.1;
// Consecutive outputs further apart than this say nothing about the velocity.
constexpr double kVelocityMaxGapS = 0.5;
// A handover correction below this fraction of its start is dropped.
constexpr double kHandoverNegligible = 1e-3;

std::string Key(const std::string& device, const std::string& transform) {
  std::string key = device;
  key += '/';
  key += transform;
  return key;
}

bool PositiveDefinite(const PoseCovariance& covariance) {
  if (!covariance.allFinite()) return false;
  const Eigen::LLT<PoseCovariance> llt(covariance);
  return llt.info() == Eigen::Success;
}

// The information-form fusion of `estimates`, or nullopt for none.
std::optional<PoseEstimate> FuseAll(const std::vector<PoseEstimate>& estimates) {
  if (estimates.empty()) return std::nullopt;
  return FusePoseEstimates(estimates);
}

}  // namespace

Fusion::Fusion(std::vector<FusionConfig> fused) {
  for (FusionConfig& config : fused) {
    Output output;
    for (const FusionSourceConfig& source_config : config.sources) {
      Source source;
      source.device = source_config.device;
      source.transform = source_config.transform;
      const std::size_t index = output.sources.size();
      for (const TransformName& name : {source.transform, source.transform.Inverse()}) {
        fused_source_[Key(source.device, name.ToString())] = {fused_.size(), index};
      }
      output.sources.push_back(std::move(source));
    }
    output.last_seen.assign(output.sources.size(), false);
    output.config = std::move(config);
    fused_.push_back(std::move(output));
  }
}

void Fusion::AddSource(const std::string& device,
                       const std::vector<LiveTransformSpec>& transforms) {
  for (const LiveTransformSpec& spec : transforms) {
    std::optional<TransformName> name;
    try {
      name = TransformName::Parse(spec.name);
    } catch (const TransformNameError& e) {
      throw FusionError("device \"" + device + "\" feeds \"" + spec.name +
                        "\", which is not a transform name: " + e.what());
    }
    device_feeds_[device].push_back(spec.name);

    const auto fused = fused_source_.find(Key(device, spec.name));
    if (fused != fused_source_.end()) {
      Source& source = fused_[fused->second.first].sources[fused->second.second];
      source.transform = *name;  // the device's own direction
      source.validity_window_s = spec.validity_window_s;
      source.fed = true;
      continue;
    }

    for (const Output& output : fused_) {
      const std::string& output_name = output.config.output.ToString();
      if (output_name != name->ToString() && output_name != name->Inverse().ToString()) continue;
      throw FusionError("device \"" + device + "\" feeds " + spec.name +
                        ", which is the fused output " + output_name +
                        ": list it among that output's sources in \"fusion\", or fuse into "
                        "another name");
    }
    for (const std::string& key : {name->ToString(), name->Inverse().ToString()}) {
      const auto it = pass_through_device_.find(key);
      if (it == pass_through_device_.end()) continue;
      std::string message = "the live transform " + spec.name + " is fed by two devices, \"";
      message += it->second;
      message += "\" and \"";
      message += device;
      message +=
          "\": to fuse them, list both as sources of one output in \"fusion\" "
          "(configs/README.md); otherwise give each tool one device";
      throw FusionError(message);
    }
    pass_through_device_[name->ToString()] = device;
    pass_through_device_[name->Inverse().ToString()] = device;
    pass_through_.push_back(spec);
  }
}

void Fusion::Check(const TransformRepository& repository) const {
  const double now = NowSeconds();
  for (std::size_t i = 0; i < fused_.size(); ++i) {
    const Output& output = fused_[i];
    const TransformName& out = output.config.output;
    for (std::size_t j = 0; j < output.sources.size(); ++j) {
      const Source& source = output.sources[j];
      std::string field = "fusion[" + std::to_string(i) + "].sources[" + std::to_string(j) + "]";
      if (!source.fed) {
        std::string feeds;
        const auto it = device_feeds_.find(source.device);
        if (it != device_feeds_.end()) {
          for (const std::string& name : it->second) {
            feeds += feeds.empty() ? "" : ", ";
            feeds += name;
          }
        }
        throw FusionError(field + ": device \"" + source.device + "\" does not feed " +
                          source.transform.ToString() +
                          " (it feeds: " + (feeds.empty() ? std::string("nothing") : feeds) + ")");
      }
      // The source in the output's direction: A_to_B with X_to_A and B_to_Y static.
      TransformName oriented = source.transform;
      if (oriented.from() == out.to() || oriented.to() == out.from()) oriented = oriented.Inverse();
      for (const auto& [from, to] :
           {std::pair(out.from(), oriented.from()), std::pair(oriented.to(), out.to())}) {
        if (from == to) continue;
        const TransformResult result = repository.Get(from, to, now);
        if (result.ok()) continue;
        std::string message = field + ": " + source.transform.ToString() + " of device \"" +
                              source.device + "\" cannot be brought to " + out.ToString() + ": " +
                              from + "To" + to;
        message += result.pose.status == PoseStatus::kInvalid
                       ? " has no path (" + result.reason + ")"
                       : " is not a path of static calibrations (" + result.PathText() + ")";
        message +=
            "; list the calibration files that define " + from + "To" + to + " in \"calibrations\"";
        throw FusionError(message);
      }
    }
  }
}

std::vector<LiveTransformSpec> Fusion::Outputs() const {
  std::vector<LiveTransformSpec> outputs = pass_through_;
  for (const Output& output : fused_) {
    LiveTransformSpec spec;
    spec.name = output.config.output.ToString();
    for (const Source& source : output.sources) {
      spec.validity_window_s = std::max(spec.validity_window_s, source.validity_window_s);
    }
    if (spec.validity_window_s <= 0) spec.validity_window_s = 1.0;  // no source fed: Check says
    outputs.push_back(spec);
  }
  return outputs;
}

std::string Fusion::SourceOf(const std::string& transform) const {
  const auto it = pass_through_device_.find(transform);
  if (it != pass_through_device_.end()) return it->second;
  for (const Output& output : fused_) {
    const TransformName& name = output.config.output;
    if (name.ToString() != transform && name.Inverse().ToString() != transform) continue;
    std::string devices;
    for (const Source& source : output.sources) {
      if (devices.find(source.device) != std::string::npos) continue;
      devices += devices.empty() ? "" : ", ";
      devices += source.device;
    }
    return devices;
  }
  return {};
}

std::string Fusion::OutputOf(const std::string& device, const std::string& transform) const {
  const auto fused = fused_source_.find(Key(device, transform));
  if (fused != fused_source_.end()) return fused_[fused->second.first].config.output.ToString();
  const auto it = pass_through_device_.find(transform);
  return it != pass_through_device_.end() && it->second == device ? transform : std::string();
}

std::optional<TimedPose> Fusion::ToOutputFrames(const Output& output, const Source& source,
                                                const TimedPose& pose,
                                                const TransformRepository& repository) const {
  const TransformName& out = output.config.output;
  TransformName oriented = source.transform;
  TimedPose a_to_b = pose;
  if (oriented.from() == out.to() || oriented.to() == out.from()) {
    oriented = oriented.Inverse();
    a_to_b.transform = pose.transform.inverse();
    if (pose.covariance) a_to_b.covariance = InverseCovariance(pose.transform, *pose.covariance);
  }
  // output = b_to_y * a_to_b * x_to_a, each static part with its covariance when it has one.
  Rigid3 b_to_y = Rigid3::Identity();
  PoseCovariance b_to_y_covariance = PoseCovariance::Zero();
  if (oriented.to() != out.to()) {
    const TransformResult result = repository.Get(oriented.to(), out.to(), pose.timestamp_s);
    if (!result.ok()) return std::nullopt;
    b_to_y = result.pose.transform;
    if (result.pose.covariance) b_to_y_covariance = *result.pose.covariance;
  }
  Rigid3 x_to_a = Rigid3::Identity();
  PoseCovariance x_to_a_covariance = PoseCovariance::Zero();
  if (out.from() != oriented.from()) {
    const TransformResult result = repository.Get(out.from(), oriented.from(), pose.timestamp_s);
    if (!result.ok()) return std::nullopt;
    x_to_a = result.pose.transform;
    if (result.pose.covariance) x_to_a_covariance = *result.pose.covariance;
  }
  TimedPose converted = a_to_b;
  const Rigid3 a_to_y = b_to_y * a_to_b.transform;
  converted.transform = a_to_y * x_to_a;
  if (a_to_b.covariance) {
    const PoseCovariance a_to_y_covariance =
        ComposeCovariance(b_to_y, b_to_y_covariance, *a_to_b.covariance);
    converted.covariance = ComposeCovariance(a_to_y, a_to_y_covariance, x_to_a_covariance);
  }
  return converted;
}

std::optional<LiveSample> Fusion::Fuse(const std::string& device, const LiveSample& sample,
                                       const TransformRepository& repository) {
  const auto fused = fused_source_.find(Key(device, sample.transform_name));
  if (fused == fused_source_.end() ||
      !fused_[fused->second.first].sources[fused->second.second].fed) {
    const auto it = pass_through_device_.find(sample.transform_name);
    if (it == pass_through_device_.end() || it->second != device) {
      throw FusionError("device \"" + device + "\" does not feed " + sample.transform_name);
    }
    return sample;  // one source: the identity pass-through
  }
  Output& output = fused_[fused->second.first];
  Source& source = output.sources[fused->second.second];
  std::optional<TimedPose> converted = ToOutputFrames(output, source, sample.pose, repository);
  if (!converted) {
    // The calibration path is gone (a calibration replaced by one of other frames): this source
    // says nothing trustworthy now.
    converted = sample.pose;
    converted->transform = Rigid3::Identity();
    converted->covariance.reset();
    converted->status = PoseStatus::kInvalid;
  }
  source.latest = converted;
  LiveSample out;
  out.transform_name = output.config.output.ToString();
  out.pose = FuseOutput(output);
  return out;
}

TimedPose Fusion::FuseOutput(Output& output) {
  std::vector<Source>& sources = output.sources;
  double newest_s = -1e300;
  for (const Source& source : sources) {
    if (source.latest) newest_s = std::max(newest_s, source.latest->timestamp_s);
  }
  auto within_window = [&](const Source& source) {
    return source.latest && newest_s - source.latest->timestamp_s <= source.validity_window_s;
  };

  std::vector<bool> seen(sources.size(), false);
  bool any_seen = false;
  bool any_covariance = false;
  double newest_seen_s = -1e300;
  for (std::size_t i = 0; i < sources.size(); ++i) {
    if (!within_window(sources[i]) || !sources[i].latest->ok()) continue;
    seen[i] = any_seen = true;
    any_covariance = any_covariance || sources[i].latest->covariance.has_value();
    newest_seen_s = std::max(newest_seen_s, sources[i].latest->timestamp_s);
  }

  TimedPose result;
  if (!any_seen) {
    // Seen by none: the newest report that says more than MISSING (OUT_OF_VOLUME, ...), if any.
    result.status = PoseStatus::kMissing;
    result.timestamp_s = newest_s;
    double best_s = -1e300;
    for (const Source& source : sources) {
      if (!within_window(source) || source.latest->status == PoseStatus::kMissing) continue;
      if (source.latest->timestamp_s <= best_s) continue;
      best_s = source.latest->timestamp_s;
      result.status = source.latest->status;
      result.transform = source.latest->transform;
    }
    result.timestamp_s = std::max(result.timestamp_s, output.last_time_s + 1e-6);
    output.last_time_s = result.timestamp_s;
    output.last_output.reset();
    output.last_seen.assign(sources.size(), false);
    output.handover_offset.setZero();
    output.velocity.setZero();
    return result;
  }

  const double time_s = std::max(newest_seen_s, output.last_time_s + 1e-6);
  // The estimates of the seen sources; older samples weigh less along the output's motion.
  auto estimate_of = [&](const TimedPose& pose) {
    PoseEstimate estimate;
    estimate.transform = pose.transform;
    const PoseTangent missed = (time_s - pose.timestamp_s) * output.velocity;
    estimate.covariance = *pose.covariance + missed * missed.transpose();
    return estimate;
  };
  // Fuses the seen sources' latest samples.
  auto fuse = [&](const std::vector<bool>& which) -> std::optional<PoseEstimate> {
    std::vector<PoseEstimate> estimates;
    const TimedPose* without_covariance = nullptr;
    for (std::size_t i = 0; i < sources.size(); ++i) {
      if (!which[i]) continue;
      const std::optional<TimedPose>& pose = sources[i].latest;
      if (!pose->covariance || !PositiveDefinite(*pose->covariance)) {
        if (!without_covariance || pose->timestamp_s > without_covariance->timestamp_s)
          without_covariance = &*pose;
        continue;
      }
      estimates.push_back(estimate_of(*pose));
    }
    if (estimates.empty() && without_covariance) {
      PoseEstimate only;
      only.transform = without_covariance->transform;
      return only;  // its identity covariance is never reported
    }
    return FuseAll(estimates);
  };

  const std::optional<PoseEstimate> raw = fuse(seen);
  result.status = PoseStatus::kOk;
  result.timestamp_s = time_s;
  if (any_covariance) result.covariance = raw->covariance;

  // Handover: carry the previous output forward by the output's velocity to now and start a
  // decaying correction from the new set's estimate to it.
  if (output.last_output && seen != output.last_seen && output.config.handover_s > 0) {
    const Rigid3 carried =
        Se3Exp((time_s - output.last_time_s) * output.velocity) * *output.last_output;
    output.handover_offset = Se3Log(carried * raw->transform.inverse());
    output.handover_start_s = time_s;
  }
  double decay = 0;
  if (output.config.handover_s > 0) {
    decay = std::exp(-(time_s - output.handover_start_s) / output.config.handover_s);
  }
  if (decay < kHandoverNegligible) {
    output.handover_offset.setZero();
    decay = 0;
  }
  const PoseTangent correction = decay * output.handover_offset;
  result.transform = Se3Exp(correction) * raw->transform;
  // The output is off the new set's estimate by the correction: say so in its covariance.
  if (result.covariance) *result.covariance += correction * correction.transpose();

  // The output's velocity, smoothed, for the weight of older samples next time.
  const double dt = time_s - output.last_time_s;
  if (output.last_output && dt > 0 && dt <= kVelocityMaxGapS) {
    const PoseTangent step = Se3Log(result.transform * output.last_output->inverse()) / dt;
    const double alpha = 1.0 - std::exp(-dt / kVelocitySmoothingS);
    output.velocity += alpha * (step - output.velocity);
  } else {
    output.velocity.setZero();
  }

  output.last_output = result.transform;
  output.last_seen = seen;
  output.last_time_s = time_s;
  return result;
}

}  // namespace ostnav::server
