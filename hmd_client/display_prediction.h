#pragma once
// Every live transform predicted to the time its frame will be on the display
// (hmd_client/pose_predictor.h), published into a repository of its own that the scene reads at
// that time. The received samples stay untouched in the client's main repository.
//
// A transform's maximum age (SceneConfig live[].max_age_s) is the predictor's horizon: a
// prediction further than that past the newest sample is MISSING, as a stale sample would be.

#include "core/transform_repository.h"
#include "hmd_client/pose_predictor.h"
#include "hmd_client/scene_config.h"

#include <map>
#include <string>

namespace ostnav::hmd {

class DisplayPrediction {
 public:
  // Declares the live transforms of `config` in `display_repository` (and its statics), each
  // with a predictor of `method`.
  DisplayPrediction(const SceneConfig& config, PosePredictorOptions::Method method,
                    TransformRepository& display_repository);

  // A new received sample of the live transform `name` (ignored for other names). After a gap
  // longer than the transform's maximum age the predictor starts afresh.
  void AddSample(const std::string& name, const TimedPose& sample);

  // Publishes every transform's prediction at `display_time_s` (process clock, increasing).
  void PublishAt(double display_time_s);

 private:
  TransformRepository& repository_;
  std::map<std::string, PosePredictor> predictors_;
  std::map<std::string, double> last_sample_s_;  // newest sample time per name
  double last_published_s_ = -1e300;
};

}  // namespace ostnav::hmd
