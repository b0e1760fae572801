#pragma once
// The SPAAM wizard's screen (ostnav-calibrate hmd): per eye, a crosshair at a given pixel and a
// few lines of text (which alignment, what the tracker sees, what to do), drawn side by side into
// the same kind of frame as the stereo renderer's (hmd_client/side_by_side_framebuffer.h), so the
// HMD shows it the same way: the left eye in the left half.
//
// The crosshair is drawn analytically in the fragment shader: each pixel gets the exact area of
// the crosshair's bars that covers it (box filter), so a crosshair at a fractional pixel has its
// intensity centroid at that pixel, not at the nearest pixel centre. Pixels follow
// hmd_client/eye_projection.h (centres at integers, top-left (0,0), v down). Its centre is left
// open (a gap) so the user sees the stylus tip inside it.
//
// Needs a current OpenGL 3.3 core context (hmd_client/gl_window.h) for its whole life.

#include "hmd_client/gl_window.h"
#include "hmd_client/side_by_side_framebuffer.h"

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ostnav::hmd {

struct Crosshair {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // centre, our pixel convention
  Eigen::Vector3f colour{0.0f, 1.0f, 0.0f};         // RGB 0..1 (bright on black: see-through)
  double arm_px = 30;                               // from the centre to each bar's end
  double gap_px = 5;                                // open centre, from the centre
  double thickness_px = 2;                          // full width of each bar
};

struct WizardEyeScreen {
  std::optional<Crosshair> crosshair;  // none: this eye shows text only
  // Text at the top, or at the bottom when the crosshair is in the upper half (never over it).
  std::vector<std::string> lines;     // white
  std::vector<std::string> warnings;  // under them, white on red (what is lost, what was refused)
};

struct WizardScreen {
  WizardEyeScreen left;
  WizardEyeScreen right;
};

class WizardScreenRenderer {
 public:
  // Throws std::invalid_argument for a non-positive size, std::runtime_error if the framebuffer
  // cannot be made.
  WizardScreenRenderer(int eye_width, int eye_height);
  ~WizardScreenRenderer();
  WizardScreenRenderer(const WizardScreenRenderer&) = delete;
  WizardScreenRenderer& operator=(const WizardScreenRenderer&) = delete;

  void Render(const WizardScreen& screen);
  // The last frame as an 8-bit BGR image, 2 * eye_width x eye_height, top row first.
  cv::Mat ReadSideBySide() const;
  // Copies the last frame onto the current window's framebuffer (scaled to its size).
  void PresentToWindow(int window_width, int window_height) const;

  int eye_width() const { return eye_width_; }
  int eye_height() const { return eye_height_; }

 private:
  struct GlResources;
  void DrawEye(const WizardEyeScreen& eye, EyeSide side, int x0);  // x0: its first column

  int eye_width_;
  int eye_height_;
  SideBySideFramebuffer frame_;
  std::unique_ptr<GlResources> gl_;
};

// Whether the space key is held down in `window` (polled; the caller detects the press).
bool SpaceKeyDown(GlWindow& window);

}  // namespace ostnav::hmd
