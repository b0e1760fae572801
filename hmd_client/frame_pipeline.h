#pragma once
// From received poses to the frame the display shows, with latency compensation (HmdApp's path,
// without the window and the network, so tests drive it with simulated motion and exact times).
//
// Each live sample enters stamped with its measurement time (process clock): the tracker's
// timestamp, not the time it arrived, so the prediction and the pose age count the whole
// pipeline (tracker, server, network). At each frame:
//   display time   = frame start + PredictionConfig::display_latency_s (when the photons leave)
//   every live pose predicted to the display time (hmd_client/display_prediction.h; "off" shows
//                    the newest sample), the scene built there (hmd_client/scene_frame.h)
//   pose age       = display time - the oldest measurement among the newest live samples: how
//                    old the data behind the picture is when it is seen (prediction hides the
//                    age from the picture, never from the HUD)
// and the HUD line says both.

#include "core/transform_repository.h"
#include "hmd_client/display_prediction.h"
#include "hmd_client/scene_config.h"
#include "hmd_client/scene_frame.h"

#include <map>
#include <memory>
#include <optional>
#include <string>

namespace ostnav::hmd {

struct FramePipelineFrame {
  SceneFrame scene;  // hud holds the pose-age part; the caller may append (fps, frame number)
  double display_time_s = 0;
  std::optional<double> pose_age_s;  // nullopt before any live sample
};

struct PoseAgeSummary {
  int frames = 0;  // frames with a pose age
  double mean_s = 0;
  double max_s = 0;
};

class FramePipeline {
 public:
  // Throws as SceneFrameBuilder (meshes that do not match the config).
  FramePipeline(const SceneConfig& config, SceneMeshIds meshes);

  // A received sample of live transform `name`, timestamp = measurement time (process clock).
  // Samples of other names are ignored.
  void AddSample(const std::string& name, const TimedPose& measured);

  // The frame that starts now (process clock) and is shown display_latency_s later.
  FramePipelineFrame Build(double frame_start_s);

  const PoseAgeSummary& pose_age() const { return age_; }
  const PredictionConfig& prediction() const { return config_.prediction; }

 private:
  SceneConfig config_;
  TransformRepository display_repository_;  // the predicted poses, at display times
  std::unique_ptr<DisplayPrediction> prediction_;
  std::unique_ptr<SceneFrameBuilder> builder_;
  std::map<std::string, double> newest_measurement_s_;  // by live transform name
  PoseAgeSummary age_;
};

}  // namespace ostnav::hmd
