#include "hmd_client/wizard_screen.h"

#include "hmd_client/gl.h"
#include "hmd_client/shader_program.h"
#include "hmd_client/text_image.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace ostnav::hmd {
namespace {

// One quad over the eye's viewport; the texture's first row is the image's top row.
constexpr const char* kVertexShader = R"(#version 330 core
out vec2 uv;
void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));
  uv = vec2(corner.x, 1.0 - corner.y);
  gl_Position = vec4(2.0 * corner - 1.0, 0.0, 1.0);
}
)";

// The crosshair's coverage of this pixel, then the text image over it. Our pixel (u, v) of a
// fragment: u = x_w - 0.5 - viewport x, v = height - 0.5 - y_w. A bar covers the pixel square
// [u - 0.5, u + 0.5] x [v - 0.5, v + 0.5] by the product of the two interval overlaps (exact for
// axis-aligned rectangles).
constexpr const char* kFragmentShader = R"(#version 330 core
in vec2 uv;
uniform sampler2D text;
uniform vec2 viewport_origin;
uniform float eye_height;
uniform int has_crosshair;
uniform vec2 centre;
uniform vec3 colour;
uniform float arm;
uniform float gap;
uniform float half_thickness;
out vec4 fragment;

float Overlap(float a0, float a1, float b0, float b1) {
  return clamp(min(a1, b1) - max(a0, b0), 0.0, 1.0);
}
// Coverage along a bar's length: the two arms [c - arm, c - gap] and [c + gap, c + arm].
float Along(float p, float c) {
  return Overlap(p - 0.5, p + 0.5, c - arm, c - gap) + Overlap(p - 0.5, p + 0.5, c + gap, c + arm);
}
float Across(float p, float c) {
  return Overlap(p - 0.5, p + 0.5, c - half_thickness, c + half_thickness);
}
void main() {
  float u = gl_FragCoord.x - 0.5 - viewport_origin.x;
  float v = eye_height - 0.5 - (gl_FragCoord.y - viewport_origin.y);
  float coverage = 0.0;
  if (has_crosshair != 0) {
    float horizontal = Along(u, centre.x) * Across(v, centre.y);
    float vertical = Along(v, centre.y) * Across(u, centre.x);
    coverage = clamp(horizontal + vertical, 0.0, 1.0);
  }
  vec4 t = texture(text, uv);
  fragment = vec4(mix(colour * coverage, t.rgb, t.a), 1.0);
}
)";

TextStyle LinesStyle(double scale) {
  TextStyle style;
  style.text_rgba = cv::Scalar(255, 255, 255, 255);
  style.scale = 0.8 * scale;
  style.thickness = std::max(1, static_cast<int>(2 * scale + 0.5));
  style.margin_px = std::max(2, static_cast<int>(8 * scale + 0.5));
  return style;
}

TextStyle WarningStyle(double scale) {
  TextStyle style = LinesStyle(scale);
  style.background_rgba = cv::Scalar(200, 0, 0, 255);
  return style;
}

}  // namespace

struct WizardScreenRenderer::GlResources {
  GLuint empty_vertex_array = 0;
  GLuint text[2] = {0, 0};  // per eye: the text of the whole eye as one RGBA image
  std::vector<std::string> uploaded[2];
  bool has_upload[2] = {false, false};
  std::unique_ptr<ShaderProgram> program;

  ~GlResources() {
    if (empty_vertex_array != 0) glDeleteVertexArrays(1, &empty_vertex_array);
    glDeleteTextures(2, text);
  }
};

WizardScreenRenderer::WizardScreenRenderer(int eye_width, int eye_height)
    : eye_width_(eye_width),
      eye_height_(eye_height),
      frame_("wizard screen", eye_width, eye_height, /*with_depth=*/false),
      gl_(std::make_unique<GlResources>()) {
  glGenVertexArrays(1, &gl_->empty_vertex_array);
  glGenTextures(2, gl_->text);
  gl_->program = std::make_unique<ShaderProgram>("wizard screen", kVertexShader, kFragmentShader);
}

WizardScreenRenderer::~WizardScreenRenderer() = default;

void WizardScreenRenderer::Render(const WizardScreen& screen) {
  frame_.DrawEyes([&](EyeSide side, int x0) {
    DrawEye(side == EyeSide::kLeft ? screen.left : screen.right, side, x0);
  });
}

void WizardScreenRenderer::DrawEye(const WizardEyeScreen& eye, EyeSide side, int x0) {
  const int index = side == EyeSide::kLeft ? 0 : 1;  // of the per-eye text textures
  // The text image of the whole eye, re-uploaded only when the text changes. A marker line
  // separates lines from warnings in the cache key.
  // The text goes to the half of the display the crosshair is not in, so it never covers it.
  const bool text_at_bottom = eye.crosshair && eye.crosshair->pixel.y() < eye_height_ / 2.0;
  std::vector<std::string> key = eye.lines;
  key.emplace_back(text_at_bottom ? "\x01 bottom" : "\x01 top");
  key.insert(key.end(), eye.warnings.begin(), eye.warnings.end());
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, gl_->text[index]);
  if (!gl_->has_upload[index] || key != gl_->uploaded[index]) {
    const double scale = eye_width_ / 1280.0;  // text keeps its size relative to the display
    std::vector<cv::Mat> blocks;
    int text_rows = 0;
    for (const auto& [lines, style] : {std::pair(&eye.lines, LinesStyle(scale)),
                                       std::pair(&eye.warnings, WarningStyle(scale))}) {
      if (lines->empty()) continue;
      blocks.push_back(TextImage(*lines, eye_width_, style));
      text_rows += blocks.back().rows;
    }
    cv::Mat image(eye_height_, eye_width_, CV_8UC4, cv::Scalar(0, 0, 0, 0));
    int top = text_at_bottom ? std::max(0, eye_height_ - text_rows) : 0;
    for (const cv::Mat& block : blocks) {
      if (top >= eye_height_) break;
      const int rows = std::min(block.rows, eye_height_ - top);
      block.rowRange(0, rows).copyTo(image.rowRange(top, top + rows));
      top += rows;
    }
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, eye_width_, eye_height_, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                 image.data);
    // One texel per pixel: nearest filtering keeps the text crisp.
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    gl_->uploaded[index] = key;
    gl_->has_upload[index] = true;
  }
  const ShaderProgram& program = *gl_->program;
  program.Use();
  program.Set("text", 0);
  program.Set("viewport_origin", Eigen::Vector2f(static_cast<float>(x0), 0.0f));
  program.Set("eye_height", static_cast<float>(eye_height_));
  program.Set("has_crosshair", eye.crosshair ? 1 : 0);
  if (eye.crosshair) {
    const Crosshair& c = *eye.crosshair;
    program.Set("centre", Eigen::Vector2f(c.pixel.cast<float>()));
    program.Set("colour", c.colour);
    program.Set("arm", static_cast<float>(c.arm_px));
    program.Set("gap", static_cast<float>(c.gap_px));
    program.Set("half_thickness", static_cast<float>(c.thickness_px / 2));
  }
  glBindVertexArray(gl_->empty_vertex_array);
  glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
  glBindVertexArray(0);
}

cv::Mat WizardScreenRenderer::ReadSideBySide() const {
  return frame_.ReadSideBySide();
}

void WizardScreenRenderer::PresentToWindow(int window_width, int window_height) const {
  frame_.PresentToWindow(window_width, window_height);
}

bool SpaceKeyDown(GlWindow& window) {
  return glfwGetKey(window.handle(), GLFW_KEY_SPACE) == GLFW_PRESS;
}

}  // namespace ostnav::hmd
