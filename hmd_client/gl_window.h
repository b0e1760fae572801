#pragma once
// The GLFW window and its OpenGL 3.3 core context.
//
// One window per process in practice: on screen (windowed or full screen on a chosen monitor,
// vsync on or off), or hidden for offscreen rendering (the renderer then draws into its own
// framebuffer object and the window only carries the context). GLFW is initialised by the first
// window and terminated with the last.

#include <stdexcept>
#include <string>

struct GLFWwindow;

namespace ostnav::hmd {

class GlWindow;

class GlWindowError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct GlWindowOptions {
  int width = 1280;  // window size in screen pixels (ignored in full screen: the monitor's mode)
  int height = 720;
  std::string title = "ostnav-hmd";
  bool visible = true;  // false: a hidden window (offscreen rendering)
  bool fullscreen = false;
  int monitor = 0;  // which monitor for full screen (glfwGetMonitors order)
  bool vsync = true;
  // Quad-buffer stereo (GLFW_STEREO: GL_BACK_LEFT and GL_BACK_RIGHT). A driver without it
  // refuses the window: GlWindowError (hmd_client/display_output.h falls back).
  bool stereo = false;
  // Shares textures, buffers and programs with this window's context (one window per eye).
  const GlWindow* share = nullptr;
};

class GlWindow {
 public:
  // Creates the window and makes its context current. Throws GlWindowError with GLFW's reason
  // (no display, no GL 3.3 core, no such monitor).
  explicit GlWindow(const GlWindowOptions& options);
  ~GlWindow();
  GlWindow(const GlWindow&) = delete;
  GlWindow& operator=(const GlWindow&) = delete;

  void MakeCurrent();
  void SwapBuffers();
  // Processes window events; true once the user asked to close (window button or Escape).
  bool PollCloseRequested();

  // The size of the default framebuffer in pixels (can differ from the window size on HiDPI).
  int framebuffer_width() const;
  int framebuffer_height() const;
  // "4.5 (Core Profile) Mesa 22.3.6 | llvmpipe (LLVM 15.0.6, 256 bits)"
  std::string Describe() const;

  GLFWwindow* handle() { return window_; }
  const GLFWwindow* handle() const { return window_; }

 private:
  GLFWwindow* window_ = nullptr;
};

}  // namespace ostnav::hmd
