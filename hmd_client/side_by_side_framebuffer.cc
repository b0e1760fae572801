#include "hmd_client/side_by_side_framebuffer.h"

#include "hmd_client/gl.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <stdexcept>

namespace ostnav::hmd {
namespace {

void DeleteObjects(GLuint framebuffer, GLuint colour, GLuint depth) {
  if (framebuffer != 0) glDeleteFramebuffers(1, &framebuffer);
  if (colour != 0) glDeleteTextures(1, &colour);
  if (depth != 0) glDeleteRenderbuffers(1, &depth);
}

}  // namespace

SideBySideFramebuffer::SideBySideFramebuffer(const std::string& owner, int eye_width,
                                             int eye_height, bool with_depth)
    : eye_width_(eye_width), eye_height_(eye_height), with_depth_(with_depth) {
  if (eye_width <= 0 || eye_height <= 0) {
    throw std::invalid_argument(owner + ": the eye's display size must be positive");
  }
  const int width = 2 * eye_width;
  glGenTextures(1, &colour_);
  glBindTexture(GL_TEXTURE_2D, colour_);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, eye_height, 0, GL_RGBA, GL_UNSIGNED_BYTE,
               nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  if (with_depth) {
    glGenRenderbuffers(1, &depth_);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, eye_height);
  }
  glGenFramebuffers(1, &framebuffer_);
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, colour_, 0);
  if (with_depth) {
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_);
  }
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    DeleteObjects(framebuffer_, colour_, depth_);  // the destructor does not run on a throw
    std::string message = owner;
    message += ": framebuffer incomplete (status ";
    message += std::to_string(status);
    message += ")";
    throw std::runtime_error(message);
  }
}

SideBySideFramebuffer::~SideBySideFramebuffer() {
  DeleteObjects(framebuffer_, colour_, depth_);
}

void SideBySideFramebuffer::DrawEyes(const std::function<void(EyeSide side, int x0)>& draw_eye) {
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glViewport(0, 0, 2 * eye_width_, eye_height_);
  glClearColor(0, 0, 0, 1);
  if (with_depth_) {
    glDepthMask(GL_TRUE);  // a depth clear writes only through the depth mask
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  } else {
    glClear(GL_COLOR_BUFFER_BIT);
  }
  for (const EyeSide side : {EyeSide::kLeft, EyeSide::kRight}) {
    const int x0 = side == EyeSide::kLeft ? 0 : eye_width_;
    glViewport(x0, 0, eye_width_, eye_height_);
    draw_eye(side, x0);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

cv::Mat SideBySideFramebuffer::ReadSideBySide() const {
  const int width = 2 * eye_width_;
  cv::Mat rgba(eye_height_, width, CV_8UC4);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer_);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width, eye_height_, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  // OpenGL's first row is the bottom one; images start at the top.
  cv::Mat flipped;
  cv::flip(rgba, flipped, 0);
  cv::Mat bgr;
  cv::cvtColor(flipped, bgr, cv::COLOR_RGBA2BGR);
  return bgr;
}

void SideBySideFramebuffer::PresentToWindow(int window_width, int window_height) const {
  glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer_);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  glBlitFramebuffer(0, 0, 2 * eye_width_, eye_height_, 0, 0, window_width, window_height,
                    GL_COLOR_BUFFER_BIT, GL_LINEAR);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

void SideBySideFramebuffer::PresentEyeToWindow(EyeSide side, int window_width,
                                               int window_height) const {
  const int x0 = side == EyeSide::kLeft ? 0 : eye_width_;
  glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer_);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  const bool same_size = window_width == eye_width_ && window_height == eye_height_;
  glBlitFramebuffer(x0, 0, x0 + eye_width_, eye_height_, 0, 0, window_width, window_height,
                    GL_COLOR_BUFFER_BIT, same_size ? GL_NEAREST : GL_LINEAR);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

}  // namespace ostnav::hmd
