#pragma once
// The HMD client program's main loop (tools/hmd_main.cc is the command line around it): a window,
// the stereo renderer, the scene, and the live transforms from ostnav-server.
//
// Each frame: hand the newly received transforms (stamped with their measurement times) to the
// frame pipeline, which predicts them to the expected display time and builds the frame's
// DrawList there (hmd_client/frame_pipeline.h); add the HUD line (pose age at display, frame
// rate) and the "no connection" banner, render both eyes, show them on the display output
// (hmd_client/display_output.h) or keep them for a snapshot. Connection changes and the
// instrument's appearing and disappearing are logged as they happen.

#include "core/transform_repository.h"
#include "hmd_client/display_output.h"
#include "hmd_client/frame_pipeline.h"
#include "hmd_client/gl_window.h"
#include "hmd_client/live_transforms.h"
#include "hmd_client/scene_config.h"
#include "hmd_client/scene_frame.h"
#include "hmd_client/stereo_renderer.h"
#include "igtl/transform_client.h"

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>

namespace ostnav::hmd {

struct HmdAppOptions {
  bool offscreen = false;                         // hidden window, frames only kept as images
  std::optional<std::filesystem::path> snapshot;  // write the last frame's PNGs here
  std::optional<int> frames;                      // stop after this many frames
  double offscreen_rate_hz = 60;                  // pacing without vsync
};

struct HmdRunSummary {
  int frames = 0;
  bool connected_at_end = false;
  double mean_frame_cpu_ms = 0;  // CPU time of build + render per frame (wall clock, offscreen)
  // Pose age at display (display time - measurement time of the oldest live pose in use) over
  // the frames that had live poses; and the prediction that hid it from the picture.
  double mean_pose_age_ms = 0;
  double max_pose_age_ms = 0;
  std::string prediction;         // "off", "constant_velocity" or "kalman"
  double display_latency_ms = 0;  // how far ahead each pose was predicted
  std::string display_mode;       // in use (quad_buffer may have fallen back to side_by_side)
  int frames_without_connection = 0;
  std::uint64_t connections = 0;  // connections made to the server (more than 1: reconnected)
};

class HmdApp {
 public:
  // Creates the window (which needs a display), the renderer and the meshes, and starts the
  // OpenIGTLink client towards config.server. Throws ConfigError-like errors naming what is
  // wrong (a mesh file, the eye calibration, the window).
  HmdApp(SceneConfig config, HmdAppOptions options);
  ~HmdApp();

  // Runs until the window closes, `stop` becomes true, or the frame count is reached.
  HmdRunSummary Run(const std::atomic<bool>& stop);

 private:
  SceneConfig config_;
  HmdAppOptions options_;
  EyePair eyes_;
  std::unique_ptr<DisplayOutput> output_;
  std::unique_ptr<StereoRenderer> renderer_;
  std::unique_ptr<FramePipeline> pipeline_;
  LiveTransformFeed feed_;
  std::unique_ptr<igtl::TransformClient> client_;
};

}  // namespace ostnav::hmd
