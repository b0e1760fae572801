#pragma once
// Where the rendered eyes go (DisplayConfig::mode): the window(s) of the HMD's displays and how
// the StereoRenderer's frame reaches them.
//
//   side_by_side    one window; the frame (left eye | right eye) scaled into it
//   window_per_eye  two windows (full screen: on `monitor` and `right_monitor`), the second
//                   sharing the first's objects, each showing one eye; vsync on the first only,
//                   so one frame waits for one vertical blank, not two
//   quad_buffer     one window with GL_BACK_LEFT and GL_BACK_RIGHT (GLFW_STEREO). Most drivers
//                   (Mesa among them) refuse it: then side_by_side, and a warning line says so
//                   (mode() and fallback_reason() tell what is in use)
//   offscreen       one hidden window that only carries the context (snapshots, tests)
//
// The first window's context is current after construction and after Present: the renderer
// lives in it.

#include "hmd_client/gl_window.h"
#include "hmd_client/scene_config.h"
#include "hmd_client/stereo_renderer.h"

#include <opencv2/core/mat.hpp>

#include <memory>
#include <string>

namespace ostnav::hmd {

class DisplayOutput {
 public:
  // Throws GlWindowError (no display, no GL 3.3 core, no such monitor).
  DisplayOutput(const DisplayConfig& config, bool offscreen);
  ~DisplayOutput();
  DisplayOutput(const DisplayOutput&) = delete;
  DisplayOutput& operator=(const DisplayOutput&) = delete;

  DisplayMode mode() const { return mode_; }  // in use (after any fallback)
  bool offscreen() const { return offscreen_; }
  // Why quad_buffer fell back to side_by_side; empty otherwise.
  const std::string& fallback_reason() const { return fallback_reason_; }
  GlWindow& main_window() { return *windows_[0]; }
  int window_count() const { return windows_[1] ? 2 : 1; }

  // Copies the renderer's last frame into every window's back buffer (nothing offscreen).
  void Draw(const StereoRenderer& renderer);
  // Shows what Draw put there (swaps every window).
  void Swap();
  // Processes events; true once a window asked to close (its button or Escape).
  bool PollCloseRequested();

  // The back buffer of window `index` (0, or 1 for the right eye) as 8-bit BGR, top row first;
  // with quad_buffer, `right` reads GL_BACK_RIGHT. For tests of what the display gets.
  cv::Mat ReadBackBuffer(int index, bool right = false);

 private:
  DisplayMode mode_;
  bool offscreen_;
  std::string fallback_reason_;
  std::unique_ptr<GlWindow> windows_[2];
  unsigned right_read_framebuffer_ = 0;  // in the second window's context: the shared texture
  unsigned right_texture_ = 0;           // the texture it wraps
};

}  // namespace ostnav::hmd
