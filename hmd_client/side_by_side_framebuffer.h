#pragma once
// The side-by-side stereo frame every HMD screen draws into (the stereo renderer's scene, the
// SPAAM wizard's crosshair screen): one framebuffer object 2 * eye_width x eye_height with the
// left eye in the left half, the eye pass that clears it and hands each eye its half, and the
// ways out of it (read back as an image, blitted to a window). One path for all, so what the
// tests read back is what the HMD shows.
//
//   SideBySideFramebuffer frame("wizard screen", 1280, 720, /*with_depth=*/false);
//   frame.DrawEyes([&](EyeSide side, int x0) { ... draw into the viewport of this eye ... });
//   const cv::Mat image = frame.ReadSideBySide();
//
// Needs a current OpenGL 3.3 core context (hmd_client/gl_window.h) for its whole life.

#include "hmd_client/eye_projection.h"

#include <opencv2/core/mat.hpp>

#include <functional>
#include <string>

namespace ostnav::hmd {

class SideBySideFramebuffer {
 public:
  // `owner` starts the error messages ("stereo renderer"). Throws std::invalid_argument for a
  // non-positive size, std::runtime_error if the framebuffer cannot be made (the driver's
  // status). with_depth adds a 24-bit depth buffer.
  SideBySideFramebuffer(const std::string& owner, int eye_width, int eye_height, bool with_depth);
  ~SideBySideFramebuffer();
  SideBySideFramebuffer(const SideBySideFramebuffer&) = delete;
  SideBySideFramebuffer& operator=(const SideBySideFramebuffer&) = delete;

  // The eye pass: binds the framebuffer, clears it to black (see-through on an optical
  // see-through display; depth to 1), starts without depth test or blending, and calls
  // draw_eye(side, x0) for the left then the right eye with the viewport set to that eye's half
  // (x0: its first column). Unbinds the framebuffer at the end.
  void DrawEyes(const std::function<void(EyeSide side, int x0)>& draw_eye);

  // The last frame as an 8-bit BGR image, 2 * eye_width x eye_height, top row first.
  cv::Mat ReadSideBySide() const;
  // Copies the last frame onto the current window's framebuffer (scaled to its size).
  void PresentToWindow(int window_width, int window_height) const;
  // Copies one eye's half onto the current draw framebuffer, scaled to the given size; pixel for
  // pixel when it is the eye's size.
  void PresentEyeToWindow(EyeSide side, int window_width, int window_height) const;
  // The colour texture holding the last frame.
  unsigned colour_texture() const { return colour_; }

  int eye_width() const { return eye_width_; }
  int eye_height() const { return eye_height_; }

 private:
  int eye_width_;
  int eye_height_;
  bool with_depth_;
  unsigned framebuffer_ = 0;
  unsigned colour_ = 0;
  unsigned depth_ = 0;
};

}  // namespace ostnav::hmd
