#include "hmd_client/display_prediction.h"

#include "hmd_client/live_transforms.h"

namespace ostnav::hmd {

DisplayPrediction::DisplayPrediction(const SceneConfig& config, PosePredictorOptions::Method method,
                                     TransformRepository& display_repository)
    : repository_(display_repository) {
  PrepareRepository(config, repository_);
  for (const LiveTransformConfig& live : config.live) {
    PosePredictorOptions options;
    options.method = method;
    options.max_prediction_s = live.max_age_s;
    options.max_extrapolation_s = std::min(options.max_extrapolation_s, live.max_age_s);
    predictors_.emplace(live.name, PosePredictor(options));
  }
}

void DisplayPrediction::AddSample(const std::string& name, const TimedPose& sample) {
  const auto found = predictors_.find(name);
  if (found == predictors_.end()) return;
  PosePredictor& predictor = found->second;
  // A gap longer than the transform's horizon (the server went away and came back) is a loss:
  // no velocity is estimated across it.
  const auto previous = last_sample_s_.find(name);
  if (previous != last_sample_s_.end() &&
      sample.timestamp_s - previous->second > predictor.options().max_prediction_s) {
    predictor.Reset();
  }
  last_sample_s_[name] = sample.timestamp_s;
  predictor.AddSample(sample);
}

void DisplayPrediction::PublishAt(double display_time_s) {
  if (display_time_s <= last_published_s_) return;  // the repository needs increasing times
  last_published_s_ = display_time_s;
  for (const auto& [name, predictor] : predictors_) {
    if (const std::optional<TimedPose> predicted = predictor.Predict(display_time_s)) {
      repository_.UpdateLive(name, *predicted);
    }
  }
}

}  // namespace ostnav::hmd
