#include "hmd_client/display_output.h"

#include "core/logging.h"
#include "hmd_client/gl.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace ostnav::hmd {
namespace {

GlWindowOptions WindowOptions(const DisplayConfig& config, int monitor, const char* title) {
  GlWindowOptions options;
  options.width = config.window_width;
  options.height = config.window_height;
  options.fullscreen = config.fullscreen;
  options.monitor = monitor;
  options.vsync = config.vsync;
  options.title = title;
  return options;
}

}  // namespace

DisplayOutput::DisplayOutput(const DisplayConfig& config, bool offscreen)
    : mode_(offscreen ? DisplayMode::kSideBySide : config.mode), offscreen_(offscreen) {
  if (offscreen) {
    GlWindowOptions hidden;
    hidden.visible = false;
    hidden.vsync = false;
    hidden.width = 64;
    hidden.height = 64;
    windows_[0] = std::make_unique<GlWindow>(hidden);
    return;
  }
  switch (config.mode) {
    case DisplayMode::kSideBySide:
      windows_[0] = std::make_unique<GlWindow>(WindowOptions(config, config.monitor, "ostnav-hmd"));
      break;
    case DisplayMode::kWindowPerEye: {
      windows_[0] =
          std::make_unique<GlWindow>(WindowOptions(config, config.monitor, "ostnav-hmd left eye"));
      GlWindowOptions right = WindowOptions(config, config.right_monitor, "ostnav-hmd right eye");
      right.share = windows_[0].get();
      right.vsync = false;
      windows_[1] = std::make_unique<GlWindow>(right);
      windows_[0]->MakeCurrent();
      break;
    }
    case DisplayMode::kQuadBuffer: {
      GlWindowOptions stereo = WindowOptions(config, config.monitor, "ostnav-hmd");
      stereo.stereo = true;
      try {
        windows_[0] = std::make_unique<GlWindow>(stereo);
      } catch (const GlWindowError& e) {
        fallback_reason_ = e.what();
        OSTNAV_LOG_WARNING("display: quad-buffer stereo refused by the driver ("
                           << fallback_reason_ << "); showing both eyes side by side instead");
        mode_ = DisplayMode::kSideBySide;
        windows_[0] =
            std::make_unique<GlWindow>(WindowOptions(config, config.monitor, "ostnav-hmd"));
      }
      break;
    }
  }
  OSTNAV_LOG_INFO("display: " << ToString(mode_) << ", " << window_count() << " window(s) of "
                              << windows_[0]->framebuffer_width() << "x"
                              << windows_[0]->framebuffer_height() << " pixels"
                              << (config.fullscreen ? ", full screen" : "")
                              << (config.vsync ? ", vsync" : ", no vsync"));
}

DisplayOutput::~DisplayOutput() {
  if (right_read_framebuffer_ != 0 && windows_[1]) {
    windows_[1]->MakeCurrent();
    glDeleteFramebuffers(1, &right_read_framebuffer_);
  }
  windows_[1].reset();
  if (windows_[0]) windows_[0]->MakeCurrent();
}

void DisplayOutput::Draw(const StereoRenderer& renderer) {
  if (offscreen_) return;
  GlWindow& first = *windows_[0];
  first.MakeCurrent();
  switch (mode_) {
    case DisplayMode::kSideBySide:
      renderer.PresentToWindow(first.framebuffer_width(), first.framebuffer_height());
      return;
    case DisplayMode::kQuadBuffer:
      glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
      glDrawBuffer(GL_BACK_LEFT);
      renderer.PresentEyeToWindow(EyeSide::kLeft, first.framebuffer_width(),
                                  first.framebuffer_height());
      glDrawBuffer(GL_BACK_RIGHT);
      renderer.PresentEyeToWindow(EyeSide::kRight, first.framebuffer_width(),
                                  first.framebuffer_height());
      glDrawBuffer(GL_BACK);
      return;
    case DisplayMode::kWindowPerEye:
      break;
  }
  renderer.PresentEyeToWindow(EyeSide::kLeft, first.framebuffer_width(),
                              first.framebuffer_height());
  // The second context reads the frame through the shared colour texture: finish it here first.
  glFinish();
  GlWindow& second = *windows_[1];
  second.MakeCurrent();
  if (right_read_framebuffer_ == 0 || right_texture_ != renderer.colour_texture()) {
    if (right_read_framebuffer_ == 0) glGenFramebuffers(1, &right_read_framebuffer_);
    right_texture_ = renderer.colour_texture();
    glBindFramebuffer(GL_READ_FRAMEBUFFER, right_read_framebuffer_);
    glFramebufferTexture2D(GL_READ_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, right_texture_,
                           0);
  }
  const int eye_w = renderer.eye_width();
  const int eye_h = renderer.eye_height();
  const int w = second.framebuffer_width();
  const int h = second.framebuffer_height();
  glBindFramebuffer(GL_READ_FRAMEBUFFER, right_read_framebuffer_);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  glBlitFramebuffer(eye_w, 0, 2 * eye_w, eye_h, 0, 0, w, h, GL_COLOR_BUFFER_BIT,
                    w == eye_w && h == eye_h ? GL_NEAREST : GL_LINEAR);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  first.MakeCurrent();
}

void DisplayOutput::Swap() {
  if (offscreen_) return;
  for (auto& window : windows_) {
    if (window) window->SwapBuffers();
  }
  windows_[0]->MakeCurrent();
}

bool DisplayOutput::PollCloseRequested() {
  bool close = false;
  for (auto& window : windows_) {
    if (window && window->PollCloseRequested()) close = true;
  }
  return close;
}

cv::Mat DisplayOutput::ReadBackBuffer(int index, bool right) {
  GlWindow& window = *windows_[index == 1 && windows_[1] ? 1 : 0];
  window.MakeCurrent();
  const int w = window.framebuffer_width();
  const int h = window.framebuffer_height();
  cv::Mat rgba(h, w, CV_8UC4);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  glReadBuffer(right ? GL_BACK_RIGHT : GL_BACK);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
  glReadBuffer(GL_BACK);
  windows_[0]->MakeCurrent();
  cv::Mat flipped;
  cv::flip(rgba, flipped, 0);
  cv::Mat bgr;
  cv::cvtColor(flipped, bgr, cv::COLOR_RGBA2BGR);
  return bgr;
}

}  // namespace ostnav::hmd
