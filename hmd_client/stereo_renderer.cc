#include "hmd_client/stereo_renderer.h"

#include "hmd_client/gl.h"
#include "hmd_client/shader_program.h"
#include "hmd_client/text_image.h"
#include "hmd_client/uncertainty_halo.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ostnav::hmd {
namespace {

constexpr const char* kMeshVertexShader = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
uniform mat4 model_view;  // object -> GL eye frame (rigid)
uniform mat4 projection;  // GL eye frame -> clip
out vec3 eye_position;
out vec3 eye_normal;
void main() {
  vec4 p = model_view * vec4(position, 1.0);
  eye_position = p.xyz;
  eye_normal = mat3(model_view) * normal;
  gl_Position = projection * p;
}
)";

// Styles as in DrawStyle: 0 shaded by a headlight, 1 unlit, 2 warning hatch (every other
// diagonal band discarded, so a flagged object can never be mistaken for a tracked one).
constexpr const char* kMeshFragmentShader = R"(#version 330 core
in vec3 eye_position;
in vec3 eye_normal;
uniform vec4 colour;
uniform int style;
out vec4 fragment;
void main() {
  if (style == 2) {
    if (mod(floor((gl_FragCoord.x + gl_FragCoord.y) / 6.0), 2.0) < 0.5) discard;
    fragment = colour;
  } else if (style == 1) {
    fragment = colour;
  } else {
    float facing = abs(dot(normalize(eye_normal), normalize(-eye_position)));
    fragment = vec4(colour.rgb * (0.3 + 0.7 * facing), colour.a);
  }
}
)";

// A textured quad covering `rect` (x0, y0, x1, y1 in normalised device coordinates); the texture's
// first row is the image's top row.
constexpr const char* kTextVertexShader = R"(#version 330 core
uniform vec4 rect;
out vec2 uv;
void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));
  uv = vec2(corner.x, 1.0 - corner.y);
  gl_Position = vec4(mix(rect.xy, rect.zw, corner), 0.0, 1.0);
}
)";

constexpr const char* kTextFragmentShader = R"(#version 330 core
in vec2 uv;
uniform sampler2D text;
out vec4 fragment;
void main() { fragment = texture(text, uv); }
)";

// A ring of pixels whose centres lie within half_width of `radius` from `centre` (window
// coordinates of the whole framebuffer, as gl_FragCoord): drawn on a quad covering it.
constexpr const char* kRingVertexShader = R"(#version 330 core
uniform vec4 rect;
void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));
  gl_Position = vec4(mix(rect.xy, rect.zw, corner), 0.0, 1.0);
}
)";

constexpr const char* kRingFragmentShader = R"(#version 330 core
uniform vec2 centre;
uniform float radius;
uniform float half_width;
uniform vec4 colour;
out vec4 fragment;
void main() {
  if (abs(distance(gl_FragCoord.xy, centre) - radius) > half_width) discard;
  fragment = colour;
}
)";

constexpr double kRingHalfWidthPx = 1.0;

int StyleCode(DrawStyle style) {
  switch (style) {
    case DrawStyle::kShaded:
      return 0;
    case DrawStyle::kUnlit:
      return 1;
    case DrawStyle::kWarning:
      return 2;
  }
  return 0;
}

// One block of text as a texture, re-uploaded only when its text changes.
struct TextTexture {
  GLuint texture = 0;
  int width = 0;
  int height = 0;
  std::vector<std::string> lines;
  bool uploaded = false;

  void Update(const std::vector<std::string>& new_lines, int width_px, const TextStyle& style) {
    if (uploaded && new_lines == lines && width_px == width) return;
    lines = new_lines;
    const cv::Mat image = TextImage(lines, width_px, style);
    width = image.cols;
    height = image.rows;
    if (texture == 0) glGenTextures(1, &texture);
    glBindTexture(GL_TEXTURE_2D, texture);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                 image.data);
    // One texel per pixel: nearest filtering keeps the text crisp.
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    uploaded = true;
  }
  ~TextTexture() {
    if (texture != 0) glDeleteTextures(1, &texture);
  }
};

TextStyle BannerStyle() {
  TextStyle style;
  style.text_rgba = cv::Scalar(255, 255, 255, 255);
  style.background_rgba = cv::Scalar(200, 0, 0, 255);
  return style;
}

TextStyle NumbersStyle() {
  TextStyle style;
  style.text_rgba = cv::Scalar(0, 255, 128, 255);
  return style;
}

TextStyle HudStyle() {
  TextStyle style;
  style.text_rgba = cv::Scalar(200, 200, 255, 255);
  style.scale = 0.6;
  style.thickness = 1;
  return style;
}

TextStyle Scaled(TextStyle style, double factor) {
  style.scale *= factor;
  style.thickness = std::max(1, static_cast<int>(std::lround(style.thickness * factor)));
  style.margin_px = std::max(2, static_cast<int>(std::lround(style.margin_px * factor)));
  return style;
}

}  // namespace

struct StereoRenderer::GlResources {
  GLuint empty_vertex_array = 0;  // core profile draws need a bound vertex array
  std::unique_ptr<ShaderProgram> mesh_program;
  std::unique_ptr<ShaderProgram> text_program;
  std::unique_ptr<ShaderProgram> ring_program;
  std::vector<std::unique_ptr<TextTexture>> halo_labels;  // one per DrawList::halos entry
  TextTexture banner;
  TextTexture numbers;
  TextTexture hud;

  ~GlResources() {
    if (empty_vertex_array != 0) glDeleteVertexArrays(1, &empty_vertex_array);
  }
};

StereoRenderer::StereoRenderer(int eye_width, int eye_height)
    : eye_width_(eye_width),
      eye_height_(eye_height),
      frame_("stereo renderer", eye_width, eye_height, /*with_depth=*/true),
      gl_(std::make_unique<GlResources>()) {
  glGenVertexArrays(1, &gl_->empty_vertex_array);
  gl_->mesh_program =
      std::make_unique<ShaderProgram>("mesh", kMeshVertexShader, kMeshFragmentShader);
  gl_->text_program =
      std::make_unique<ShaderProgram>("text", kTextVertexShader, kTextFragmentShader);
  gl_->ring_program =
      std::make_unique<ShaderProgram>("ring", kRingVertexShader, kRingFragmentShader);
}

StereoRenderer::~StereoRenderer() = default;

int StereoRenderer::AddMesh(GpuMesh mesh) {
  meshes_.push_back(std::move(mesh));
  return static_cast<int>(meshes_.size()) - 1;
}

void StereoRenderer::Render(const DrawList& list, const EyePair& eyes) {
  for (const GlEyeMatrices* eye : {&eyes.left, &eyes.right}) {
    if (eye->width != eye_width_ || eye->height != eye_height_) {
      throw std::invalid_argument("stereo renderer: an eye is " + std::to_string(eye->width) + "x" +
                                  std::to_string(eye->height) + " pixels, the renderer " +
                                  std::to_string(eye_width_) + "x" + std::to_string(eye_height_));
    }
  }
  for (const DrawItem& item : list.items) {
    if (item.mesh < 0 || item.mesh >= mesh_count()) {
      throw std::invalid_argument("stereo renderer: a draw item names mesh " +
                                  std::to_string(item.mesh) + " of " +
                                  std::to_string(mesh_count()));
    }
  }
  // Text keeps its size relative to the display (the styles are for 1280 pixels per eye).
  const double text_scale = eye_width_ / 1280.0;
  gl_->banner.Update(list.banner, eye_width_, Scaled(BannerStyle(), text_scale));
  gl_->numbers.Update(list.numbers, eye_width_, Scaled(NumbersStyle(), text_scale));
  gl_->hud.Update(
      list.hud.empty() ? std::vector<std::string>{} : std::vector<std::string>{list.hud},
      eye_width_, Scaled(HudStyle(), text_scale));
  while (gl_->halo_labels.size() < list.halos.size()) {
    gl_->halo_labels.push_back(std::make_unique<TextTexture>());
  }
  for (std::size_t i = 0; i < list.halos.size(); ++i) {
    TextStyle style = Scaled(HudStyle(), text_scale);
    const Eigen::Vector4f& c = list.halos[i].colour;
    style.text_rgba = cv::Scalar(255 * c[0], 255 * c[1], 255 * c[2], 255);
    style.margin_px = 2;
    const std::string& label = list.halos[i].label;
    gl_->halo_labels[i]->Update(
        label.empty() ? std::vector<std::string>{} : std::vector<std::string>{label},
        eye_width_ / 4, style);
  }
  frame_.DrawEyes([&](EyeSide side, int x0) {
    DrawEye(list, side == EyeSide::kLeft ? eyes.left : eyes.right, x0);
  });
}

void StereoRenderer::DrawEye(const DrawList& list, const GlEyeMatrices& eye, int x0) {
  glDepthRange(0.0, 1.0);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_CULL_FACE);  // meshes from files do not all wind their triangles the same way
  const ShaderProgram& program = *gl_->mesh_program;
  program.Use();
  program.Set("projection", Eigen::Matrix4f(eye.projection.cast<float>()));
  // Opaque items first with depth writes, then translucent ones blended over them from the
  // farthest to the nearest as this eye sees them (their bounding boxes' centres), so a
  // translucent surface in front tints what lies behind it and never the other way round.
  std::vector<const DrawItem*> opaque;
  std::vector<std::pair<double, const DrawItem*>> translucent;
  for (const DrawItem& item : list.items) {
    if (item.colour[3] >= 1.0f) {
      opaque.push_back(&item);
      continue;
    }
    const Eigen::Vector3d centre = meshes_[static_cast<std::size_t>(item.mesh)].centre();
    const Eigen::Vector3d in_gl_eye =
        eye.view.topLeftCorner<3, 3>() * (item.object_to_hmd * (item.scale * centre)) +
        eye.view.topRightCorner<3, 1>();
    translucent.emplace_back(-in_gl_eye.z(), &item);  // GL looks down -z: distance is -z
  }
  std::stable_sort(translucent.begin(), translucent.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<const DrawItem*> back_to_front;
  for (const auto& [distance, item] : translucent) back_to_front.push_back(item);
  for (const bool translucent_pass : {false, true}) {
    if (translucent_pass) {
      glEnable(GL_BLEND);
      glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
      glDepthMask(GL_FALSE);
    } else {
      glDisable(GL_BLEND);
      glDepthMask(GL_TRUE);
    }
    for (const DrawItem* item_pointer : translucent_pass ? back_to_front : opaque) {
      const DrawItem& item = *item_pointer;
      // Compose in double, then hand the GPU one float matrix: millimetre positions stay exact.
      const Eigen::Matrix4d model_view =
          eye.view * item.object_to_hmd.matrix() *
          Eigen::Vector4d(item.scale, item.scale, item.scale, 1.0).asDiagonal().toDenseMatrix();
      program.Set("model_view", Eigen::Matrix4f(model_view.cast<float>()));
      program.Set("colour", item.colour);
      program.Set("style", StyleCode(item.style));
      meshes_[static_cast<std::size_t>(item.mesh)].Draw();
    }
  }
  glDepthMask(GL_TRUE);
  DrawHalos(list, eye, x0);
  DrawOverlays(list, x0);
}

void StereoRenderer::DrawHalos(const DrawList& list, const GlEyeMatrices& eye, int x0) {
  if (list.halos.empty()) return;
  glDisable(GL_DEPTH_TEST);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glBindVertexArray(gl_->empty_vertex_array);
  glViewport(x0, 0, eye_width_, eye_height_);
  const SpaamMatrix g = SpaamFromGl(eye);
  const float w = static_cast<float>(eye_width_);
  const float h = static_cast<float>(eye_height_);
  const auto ndc_x = [w](double u) { return static_cast<float>(2.0 * (u + 0.5) / w - 1.0); };
  const auto ndc_y = [h](double v) { return static_cast<float>(1.0 - 2.0 * (v + 0.5) / h); };
  for (std::size_t i = 0; i < list.halos.size(); ++i) {
    const HaloMark& mark = list.halos[i];
    UncertainPoint point;
    point.point = mark.centre_in_hmd;
    point.covariance = mark.covariance_in_hmd;
    const Halo halo = ComputeHalo(g, point);
    if (!halo.on_screen || !(halo.radius_95_px > 0)) continue;
    const Eigen::Vector2d& c = halo.centre_px;
    const double reach = halo.radius_95_px + kRingHalfWidthPx + 1;
    const ShaderProgram& ring = *gl_->ring_program;
    ring.Use();
    ring.Set("rect", Eigen::Vector4f(ndc_x(c.x() - reach), ndc_y(c.y() + reach),
                                     ndc_x(c.x() + reach), ndc_y(c.y() - reach)));
    const Eigen::Vector2d window = GlWindowFromPixel(c, eye_height_);
    ring.Set("centre",
             Eigen::Vector2f(static_cast<float>(x0 + window.x()), static_cast<float>(window.y())));
    ring.Set("radius", static_cast<float>(halo.radius_95_px));
    ring.Set("half_width", static_cast<float>(kRingHalfWidthPx));
    ring.Set("colour", mark.colour);
    glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    // The number just right of the ring, level with its centre.
    const TextTexture& label = *gl_->halo_labels[i];
    if (label.lines.empty()) continue;
    const ShaderProgram& text = *gl_->text_program;
    text.Use();
    text.Set("text", 0);
    glActiveTexture(GL_TEXTURE0);
    const double left = c.x() + halo.radius_95_px + 4;
    const double top = c.y() - 0.5 * label.height;
    text.Set("rect", Eigen::Vector4f(ndc_x(left - 0.5), ndc_y(top + label.height - 0.5),
                                     ndc_x(left + label.width - 0.5), ndc_y(top - 0.5)));
    glBindTexture(GL_TEXTURE_2D, label.texture);
    glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
  }
  glBindVertexArray(0);
  glDisable(GL_BLEND);
}

void StereoRenderer::DrawOverlays(const DrawList& list, int x0) {
  (void)list;
  glDisable(GL_DEPTH_TEST);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  const ShaderProgram& program = *gl_->text_program;
  program.Use();
  program.Set("text", 0);
  glActiveTexture(GL_TEXTURE0);
  glBindVertexArray(gl_->empty_vertex_array);
  glViewport(x0, 0, eye_width_, eye_height_);
  // Places a block with its top-left corner `top_px` pixels below the top of the eye's display.
  const auto draw_block = [&](const TextTexture& block, int top_px) {
    if (block.lines.empty()) return;
    const float w = static_cast<float>(eye_width_);
    const float h = static_cast<float>(eye_height_);
    const Eigen::Vector4f rect(-1.0f, 1.0f - 2.0f * static_cast<float>(top_px + block.height) / h,
                               -1.0f + 2.0f * static_cast<float>(block.width) / w,
                               1.0f - 2.0f * static_cast<float>(top_px) / h);
    program.Set("rect", rect);
    glBindTexture(GL_TEXTURE_2D, block.texture);
    glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
  };
  const int banner_height = gl_->banner.lines.empty() ? 0 : gl_->banner.height;
  draw_block(gl_->banner, 0);
  draw_block(gl_->numbers, banner_height);
  draw_block(gl_->hud, eye_height_ - gl_->hud.height);
  glBindVertexArray(0);
  glDisable(GL_BLEND);
}

cv::Mat StereoRenderer::ReadSideBySide() const {
  return frame_.ReadSideBySide();
}

void StereoRenderer::PresentToWindow(int window_width, int window_height) const {
  frame_.PresentToWindow(window_width, window_height);
}

void StereoRenderer::PresentEyeToWindow(EyeSide side, int window_width, int window_height) const {
  frame_.PresentEyeToWindow(side, window_width, window_height);
}

unsigned StereoRenderer::colour_texture() const {
  return frame_.colour_texture();
}

void StereoRenderer::Finish() {
  glFinish();
}

}  // namespace ostnav::hmd
