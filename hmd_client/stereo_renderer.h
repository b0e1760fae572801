#pragma once
// The stereo renderer: draws a DrawList for the left and the right eye, side by side, into its own
// framebuffer object (the left eye in the left half; hmd_client/side_by_side_framebuffer.h). The
// same path serves the screen (the framebuffer is blitted to the window) and offscreen use (read
// back as an image), so what the tests read is what the surgeon sees.
//
// Pixels follow hmd_client/eye_projection.h: an image read back has its top-left pixel at row 0,
// column 0, and pixel centres at integer coordinates, so a point the eye calibration projects to
// pixel (u, v) of the left eye lands at column u, row v; in the right eye at column width + u.
//
// Needs a current OpenGL 3.3 core context (hmd_client/gl_window.h) for its whole life.

#include "hmd_client/draw_list.h"
#include "hmd_client/eye_projection.h"
#include "hmd_client/gpu_mesh.h"
#include "hmd_client/side_by_side_framebuffer.h"

#include <opencv2/core/mat.hpp>

#include <array>
#include <memory>
#include <vector>

namespace ostnav::hmd {

struct EyePair {
  GlEyeMatrices left;
  GlEyeMatrices right;
};

class StereoRenderer {
 public:
  // One eye's display is eye_width x eye_height pixels (both eyes the same). Throws
  // std::runtime_error if the framebuffer cannot be made (the driver's status).
  StereoRenderer(int eye_width, int eye_height);
  ~StereoRenderer();
  StereoRenderer(const StereoRenderer&) = delete;
  StereoRenderer& operator=(const StereoRenderer&) = delete;

  // Takes ownership of a mesh; DrawItem::mesh refers to it by the returned index.
  int AddMesh(GpuMesh mesh);
  int mesh_count() const { return static_cast<int>(meshes_.size()); }

  // Draws both eyes (black background, see-through on an optical see-through display). Throws
  // std::invalid_argument if an eye's size differs from the renderer's or an item names no mesh.
  void Render(const DrawList& list, const EyePair& eyes);

  // The last frame as an 8-bit BGR image, 2 * eye_width x eye_height, top row first.
  cv::Mat ReadSideBySide() const;
  // Copies the last frame onto the current window's framebuffer (scaled to its size).
  void PresentToWindow(int window_width, int window_height) const;
  // Copies one eye's half onto the current draw framebuffer (the window's back buffer, or the
  // buffer glDrawBuffer chose, e.g. GL_BACK_RIGHT), scaled to the given size; pixel for pixel
  // when it is the eye's size. Needs the renderer's own context current.
  void PresentEyeToWindow(EyeSide side, int window_width, int window_height) const;
  // The colour texture holding the last frame (2 * eye_width x eye_height, the left eye in the
  // left half), for presenting from another context that shares objects with this one.
  unsigned colour_texture() const;
  // Waits until the GPU has finished the frame (for honest timing).
  static void Finish();

  int eye_width() const { return eye_width_; }
  int eye_height() const { return eye_height_; }

 private:
  struct GlResources;
  void DrawEye(const DrawList& list, const GlEyeMatrices& eye, int x0);
  void DrawHalos(const DrawList& list, const GlEyeMatrices& eye, int x0);
  void DrawOverlays(const DrawList& list, int x0);

  int eye_width_;
  int eye_height_;
  SideBySideFramebuffer frame_;
  std::vector<GpuMesh> meshes_;
  std::unique_ptr<GlResources> gl_;
};

}  // namespace ostnav::hmd
