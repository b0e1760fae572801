#pragma once
// The HMD client program's main loop (tools/hmd_main.cc is the command line around it): a window,
// the stereo renderer, the scene, and the live transforms from ostnav-server.
//
// Each frame: copy the newest transforms into the repository, build the frame's DrawList at the
// display time (hmd_client/scene_frame.h), add the HUD line (pose age at display, frame rate) and
// the "no connection" banner, render both eyes, show them (or keep them for a snapshot).

#include "core/transform_repository.h"
#include "hmd_client/gl_window.h"
#include "hmd_client/live_transforms.h"
#include "hmd_client/scene_config.h"
#include "hmd_client/scene_frame.h"
#include "hmd_client/stereo_renderer.h"
#include "igtl/transform_client.h"

#include <atomic>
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
  std::unique_ptr<GlWindow> window_;
  std::unique_ptr<StereoRenderer> renderer_;
  std::unique_ptr<SceneFrameBuilder> builder_;
  TransformRepository repository_;
  LiveTransformFeed feed_;
  std::unique_ptr<igtl::TransformClient> client_;
};

}  // namespace ostnav::hmd
