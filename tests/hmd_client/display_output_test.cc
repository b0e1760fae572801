// The display modes under the virtual display (Xvfb and Mesa when there is no screen): one
// window per eye shows exactly the pixels of the side-by-side frame's halves; side by side one
// window shows the whole frame; quad-buffer stereo, which Mesa refuses, falls back to side by
// side and says why; full screen on a monitor that does not exist is refused with a reason.

#include "hmd_client/display_output.h"
#include "hmd_client/shapes.h"
#include "hmd_client/stereo_renderer.h"
#include "tests/hmd_client/render_test_support.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

namespace ostnav::hmd {
namespace {

constexpr int kWidth = 320;
constexpr int kHeight = 240;

// Makes sure a display exists (Xvfb when DISPLAY is unset) for the visible windows below.
void EnsureDisplay() {
  static const auto window = testing::MakeHiddenWindow();
  (void)window;
}

EyePair Eyes() {
  EyeIntrinsics k;
  k.fx = k.fy = 280;
  k.cx = 161.2;
  k.cy = 118.7;
  k.width = kWidth;
  k.height = kHeight;
  return {
      GlMatricesFromEye(EyeFromIntrinsics(k, Rigid3::Identity(), EyeSide::kLeft, 64), 50, 3000),
      GlMatricesFromEye(EyeFromIntrinsics(k, Rigid3::Identity(), EyeSide::kRight, 64), 50, 3000)};
}

// A few coloured shapes and some text, different in each eye by parallax.
void RenderScene(StereoRenderer& renderer) {
  const int sphere = renderer.AddMesh(GpuMesh::Triangles(SphereMesh({-30, 10, 400}, 25)));
  const int box = renderer.AddMesh(GpuMesh::Triangles(BoxMesh({40, -20, 500}, {40, 30, 20})));
  DrawList list;
  DrawItem item;
  item.mesh = sphere;
  item.colour = {1, 0.8f, 0.2f, 1};
  list.items.push_back(item);
  item.mesh = box;
  item.colour = {0.2f, 0.6f, 1, 0.6f};
  list.items.push_back(item);
  list.banner = {"TRACKING LOST - test"};
  list.hud = "pose age 21 ms at display";
  renderer.Render(list, Eyes());
}

double MaxDifference(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size()) return 1e9;
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  double max = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &max);
  return max;
}

DisplayConfig Windowed(DisplayMode mode, int width, int height) {
  DisplayConfig config;
  config.mode = mode;
  config.vsync = false;
  config.window_width = width;
  config.window_height = height;
  return config;
}

TEST(DisplayOutputTest, WindowPerEyeShowsTheSamePixelsAsSideBySide) {
  EnsureDisplay();
  DisplayOutput output(Windowed(DisplayMode::kWindowPerEye, kWidth, kHeight), false);
  ASSERT_EQ(output.mode(), DisplayMode::kWindowPerEye);
  ASSERT_EQ(output.window_count(), 2);
  StereoRenderer renderer(kWidth, kHeight);
  RenderScene(renderer);
  const cv::Mat side_by_side = renderer.ReadSideBySide();
  output.Draw(renderer);
  const cv::Mat left = output.ReadBackBuffer(0);
  const cv::Mat right = output.ReadBackBuffer(1);
  ASSERT_EQ(left.cols, kWidth);
  ASSERT_EQ(left.rows, kHeight);
  EXPECT_EQ(MaxDifference(left, side_by_side(cv::Rect(0, 0, kWidth, kHeight))), 0.0);
  EXPECT_EQ(MaxDifference(right, side_by_side(cv::Rect(kWidth, 0, kWidth, kHeight))), 0.0);
  // Not trivially equal: the eyes differ, and something is drawn.
  EXPECT_GT(MaxDifference(left, right), 100.0);
  EXPECT_GT(cv::countNonZero(left.reshape(1)), 1000);
  output.Swap();
  EXPECT_FALSE(output.PollCloseRequested());
}

TEST(DisplayOutputTest, SideBySideShowsTheWholeFrame) {
  EnsureDisplay();
  DisplayOutput output(Windowed(DisplayMode::kSideBySide, 2 * kWidth, kHeight), false);
  ASSERT_EQ(output.mode(), DisplayMode::kSideBySide);
  ASSERT_EQ(output.window_count(), 1);
  StereoRenderer renderer(kWidth, kHeight);
  RenderScene(renderer);
  output.Draw(renderer);
  EXPECT_EQ(MaxDifference(output.ReadBackBuffer(0), renderer.ReadSideBySide()), 0.0);
}

TEST(DisplayOutputTest, QuadBufferFallsBackToSideBySideWhenTheDriverRefusesIt) {
  EnsureDisplay();
  DisplayOutput output(Windowed(DisplayMode::kQuadBuffer, kWidth, kHeight), false);
  StereoRenderer renderer(kWidth, kHeight);
  RenderScene(renderer);
  output.Draw(renderer);
  const cv::Mat frame = renderer.ReadSideBySide();
  if (output.mode() == DisplayMode::kQuadBuffer) {
    // A driver with stereo visuals: each back buffer holds its eye.
    EXPECT_TRUE(output.fallback_reason().empty());
    EXPECT_EQ(
        MaxDifference(output.ReadBackBuffer(0, false), frame(cv::Rect(0, 0, kWidth, kHeight))),
        0.0);
    EXPECT_EQ(
        MaxDifference(output.ReadBackBuffer(0, true), frame(cv::Rect(kWidth, 0, kWidth, kHeight))),
        0.0);
    return;
  }
  // Mesa (llvmpipe) has no stereo visuals: side by side, with the driver's refusal kept.
  EXPECT_EQ(output.mode(), DisplayMode::kSideBySide);
  EXPECT_NE(output.fallback_reason().find("quad-buffer stereo"), std::string::npos)
      << output.fallback_reason();
  EXPECT_EQ(output.window_count(), 1);
  // The frame still reaches the window, scaled into it.
  EXPECT_GT(cv::countNonZero(output.ReadBackBuffer(0).reshape(1)), 1000);
}

TEST(DisplayOutputTest, FullScreenOnAMonitorThatDoesNotExistIsRefused) {
  EnsureDisplay();
  DisplayConfig config = Windowed(DisplayMode::kSideBySide, kWidth, kHeight);
  config.fullscreen = true;
  config.monitor = 7;
  try {
    DisplayOutput output(config, false);
    FAIL() << "a window on monitor 7";
  } catch (const GlWindowError& e) {
    EXPECT_NE(std::string(e.what()).find("no monitor 7"), std::string::npos) << e.what();
  }
  // Monitor 0 exists: the window covers it.
  config.monitor = 0;
  DisplayOutput output(config, false);
  EXPECT_GE(output.main_window().framebuffer_width(), kWidth);
  EXPECT_GE(output.main_window().framebuffer_height(), kHeight);
}

}  // namespace
}  // namespace ostnav::hmd
