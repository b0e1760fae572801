#include "hmd_client/frame_pipeline.h"

#include <algorithm>
#include <cstdio>

namespace ostnav::hmd {

FramePipeline::FramePipeline(const SceneConfig& config, SceneMeshIds meshes) : config_(config) {
  prediction_ =
      std::make_unique<DisplayPrediction>(config_, config_.prediction.method, display_repository_);
  builder_ = std::make_unique<SceneFrameBuilder>(config_, std::move(meshes));
}

void FramePipeline::AddSample(const std::string& name, const TimedPose& measured) {
  const auto known = std::find_if(config_.live.begin(), config_.live.end(),
                                  [&name](const LiveTransformConfig& l) { return l.name == name; });
  if (known == config_.live.end()) return;
  prediction_->AddSample(name, measured);
  double& newest = newest_measurement_s_[name];
  newest = std::max(newest, measured.timestamp_s);
}

FramePipelineFrame FramePipeline::Build(double frame_start_s) {
  FramePipelineFrame out;
  out.display_time_s = frame_start_s + config_.prediction.display_latency_s;
  prediction_->PublishAt(out.display_time_s);
  out.scene = builder_->Build(display_repository_, out.display_time_s);
  std::optional<double> oldest;
  for (const auto& [name, measured_s] : newest_measurement_s_) {
    oldest = oldest ? std::min(*oldest, measured_s) : measured_s;
  }
  std::string hud = "pose age ";
  if (oldest) {
    out.pose_age_s = out.display_time_s - *oldest;
    ++age_.frames;
    age_.mean_s += (*out.pose_age_s - age_.mean_s) / age_.frames;
    age_.max_s = std::max(age_.max_s, *out.pose_age_s);
    char text[32];
    std::snprintf(text, sizeof(text), "%.0f ms", 1000.0 * *out.pose_age_s);
    hud += text;
  } else {
    hud += "--";
  }
  hud += " at display";
  if (config_.prediction.method == PosePredictorOptions::Method::kOff) {
    hud += " (not predicted)";
  } else {
    char text[64];
    std::snprintf(text, sizeof(text), " (predicted, %s, +%.0f ms)",
                  config_.prediction.method == PosePredictorOptions::Method::kKalman
                      ? "Kalman"
                      : "constant velocity",
                  1000.0 * config_.prediction.display_latency_s);
    hud += text;
  }
  out.scene.list.hud = hud;
  return out;
}

}  // namespace ostnav::hmd
