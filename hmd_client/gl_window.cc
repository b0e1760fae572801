#include "hmd_client/gl_window.h"

#include "hmd_client/gl.h"

#include <mutex>
#include <string>

namespace ostnav::hmd {
namespace {

std::mutex glfw_mutex;
int window_count = 0;
std::string last_glfw_error;

void RecordGlfwError(int code, const char* description) {
  last_glfw_error = description != nullptr ? description : "unknown";
  last_glfw_error += " (GLFW error ";
  last_glfw_error += std::to_string(code);
  last_glfw_error += ')';
}

[[noreturn]] void Fail(const std::string& what) {
  std::string message = "OpenGL window: ";
  message += what;
  if (!last_glfw_error.empty()) {
    message += ": ";
    message += last_glfw_error;
  }
  throw GlWindowError(message);
}

}  // namespace

GlWindow::GlWindow(const GlWindowOptions& options) {
  std::lock_guard lock(glfw_mutex);
  last_glfw_error.clear();
  glfwSetErrorCallback(RecordGlfwError);
  if (window_count == 0 && glfwInit() != GLFW_TRUE) {
    Fail("cannot initialise GLFW (is DISPLAY set to a running X server?)");
  }
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_VISIBLE, options.visible ? GLFW_TRUE : GLFW_FALSE);
  glfwWindowHint(GLFW_DOUBLEBUFFER, GLFW_TRUE);
  glfwWindowHint(GLFW_STEREO, options.stereo ? GLFW_TRUE : GLFW_FALSE);

  GLFWmonitor* monitor = nullptr;
  int width = options.width;
  int height = options.height;
  if (options.fullscreen && options.visible) {
    int count = 0;
    GLFWmonitor** monitors = glfwGetMonitors(&count);
    if (options.monitor < 0 || options.monitor >= count) {
      if (window_count == 0) glfwTerminate();
      Fail("no monitor " + std::to_string(options.monitor) + " (there are " +
           std::to_string(count) + ")");
    }
    monitor = monitors[options.monitor];
    const GLFWvidmode* mode = glfwGetVideoMode(monitor);
    width = mode->width;
    height = mode->height;
    glfwWindowHint(GLFW_REFRESH_RATE, mode->refreshRate);
  }
  GLFWwindow* share = options.share != nullptr ? options.share->window_ : nullptr;
  window_ = glfwCreateWindow(width, height, options.title.c_str(), monitor, share);
  if (window_ == nullptr) {
    if (window_count == 0) glfwTerminate();
    Fail(options.stereo ? "cannot create a window with an OpenGL 3.3 core context and "
                          "quad-buffer stereo"
                        : "cannot create a window with an OpenGL 3.3 core context");
  }
  ++window_count;
  glfwMakeContextCurrent(window_);
  glfwSwapInterval(options.vsync ? 1 : 0);
}

GlWindow::~GlWindow() {
  std::lock_guard lock(glfw_mutex);
  glfwDestroyWindow(window_);
  if (--window_count == 0) glfwTerminate();
}

void GlWindow::MakeCurrent() {
  glfwMakeContextCurrent(window_);
}

void GlWindow::SwapBuffers() {
  glfwSwapBuffers(window_);
}

bool GlWindow::PollCloseRequested() {
  glfwPollEvents();
  if (glfwGetKey(window_, GLFW_KEY_ESCAPE) == GLFW_PRESS) glfwSetWindowShouldClose(window_, 1);
  return glfwWindowShouldClose(window_) != 0;
}

int GlWindow::framebuffer_width() const {
  int width = 0;
  int height = 0;
  glfwGetFramebufferSize(window_, &width, &height);
  return width;
}

int GlWindow::framebuffer_height() const {
  int width = 0;
  int height = 0;
  glfwGetFramebufferSize(window_, &width, &height);
  return height;
}

std::string GlWindow::Describe() const {
  const auto text = [](GLenum name) {
    const GLubyte* value = glGetString(name);
    return value != nullptr ? std::string(reinterpret_cast<const char*>(value)) : std::string("?");
  };
  std::string description = text(GL_VERSION);
  description += " | ";
  description += text(GL_RENDERER);
  return description;
}

}  // namespace ostnav::hmd
