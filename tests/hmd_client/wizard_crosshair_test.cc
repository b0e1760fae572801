// The SPAAM wizard's crosshair, rendered offscreen through the real GL path (Xvfb + Mesa when
// there is no display) and read back: its intensity centroid lands on the pixel it was asked for,
// fractional positions included, in each eye of the side-by-side frame.
#include "hmd_client/wizard_screen.h"

#include "tests/hmd_client/render_test_support.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace ostnav::hmd {
namespace {

using testing::MakeHiddenWindow;

constexpr int kWidth = 640;
constexpr int kHeight = 400;

// Intensity-weighted centroid (our pixel convention) of the gray image inside `box`.
Eigen::Vector2d Centroid(const cv::Mat& bgr, const cv::Rect& box) {
  cv::Mat gray;
  cv::cvtColor(bgr(box), gray, cv::COLOR_BGR2GRAY);
  double sum = 0, su = 0, sv = 0;
  for (int v = 0; v < gray.rows; ++v) {
    for (int u = 0; u < gray.cols; ++u) {
      const double w = gray.at<unsigned char>(v, u);
      sum += w;
      su += w * (box.x + u);
      sv += w * (box.y + v);
    }
  }
  return sum > 0 ? Eigen::Vector2d(su / sum, sv / sum) : Eigen::Vector2d(NAN, NAN);
}

double Brightness(const cv::Mat& bgr, const cv::Rect& box) {
  return cv::sum(bgr(box))[1];  // green channel
}

TEST(WizardCrosshair, LandsOnItsPixelWithinAFractionOfAPixelInEachEye) {
  const auto window = MakeHiddenWindow();
  WizardScreenRenderer renderer(kWidth, kHeight);
  const std::vector<Eigen::Vector2d> positions = {
      {320.0, 200.0}, {100.37, 250.81}, {575.5, 320.25}, {60.9, 340.6}, {433.12, 150.5}};
  double worst = 0;
  for (const bool left : {true, false}) {
    for (const Eigen::Vector2d& pixel : positions) {
      Crosshair crosshair;
      crosshair.pixel = pixel;
      crosshair.arm_px = 20;
      crosshair.gap_px = 4;
      crosshair.thickness_px = 2;
      WizardScreen screen;
      WizardEyeScreen& eye = left ? screen.left : screen.right;
      eye.crosshair = crosshair;
      // Text at the top of both eyes, as in the wizard: it must not move the crosshair.
      eye.lines = {"SPAAM left eye: alignment 3 of 20"};
      (left ? screen.right : screen.left).lines = {"keep this eye closed"};
      renderer.Render(screen);
      const cv::Mat image = renderer.ReadSideBySide();
      ASSERT_EQ(image.cols, 2 * kWidth);
      ASSERT_EQ(image.rows, kHeight);
      const int x0 = left ? 0 : kWidth;
      const int reach = 24;  // arm plus a margin
      const cv::Rect box(x0 + static_cast<int>(std::floor(pixel.x())) - reach,
                         static_cast<int>(std::floor(pixel.y())) - reach, 2 * reach + 1,
                         2 * reach + 1);
      const Eigen::Vector2d found = Centroid(image, box) - Eigen::Vector2d(x0, 0);
      const double error = (found - pixel).norm();
      worst = std::max(worst, error);
      EXPECT_LT(error, 0.5) << (left ? "left" : "right") << " eye at " << pixel.transpose()
                            << ": centroid " << found.transpose();
      // The same place in the other eye stays black (no crosshair there), and the open centre
      // is dark so the tip shows through.
      const cv::Rect other(box.x + (left ? kWidth : -kWidth), box.y, box.width, box.height);
      EXPECT_EQ(Brightness(image, other), 0.0);
      const cv::Rect centre(x0 + static_cast<int>(std::lround(pixel.x())) - 1,
                            static_cast<int>(std::lround(pixel.y())) - 1, 3, 3);
      EXPECT_EQ(Brightness(image, centre), 0.0) << pixel.transpose();
    }
  }
  std::printf("crosshair centroid error: worst %.3f px over %zu positions x 2 eyes\n", worst,
              positions.size());
}

TEST(WizardCrosshair, WarningsAndLinesAreDrawnAndAnEyeWithoutCrosshairIsText) {
  const auto window = MakeHiddenWindow();
  WizardScreenRenderer renderer(kWidth, kHeight);
  WizardScreen screen;
  screen.left.lines = {"line one", "line two"};
  screen.left.warnings = {"STYLUS TIP MISSING: alignments are not taken"};
  renderer.Render(screen);
  const cv::Mat image = renderer.ReadSideBySide();
  // The warning's red band is under the two lines, in the left eye only.
  cv::Mat red_mask;
  cv::inRange(image, cv::Scalar(0, 0, 150), cv::Scalar(60, 60, 255), red_mask);
  const cv::Rect band = cv::boundingRect(red_mask);
  EXPECT_GT(band.area(), 0);
  EXPECT_LT(band.x + band.width, kWidth + 1);
  EXPECT_GT(band.y, 20);
  // Nothing in the right eye, nothing below the text in the left.
  EXPECT_EQ(cv::sum(image(cv::Rect(kWidth, 0, kWidth, kHeight)))[0] +
                cv::sum(image(cv::Rect(kWidth, 0, kWidth, kHeight)))[2],
            0.0);
  EXPECT_EQ(cv::sum(image(cv::Rect(0, 200, kWidth, 200)))[1], 0.0);
  EXPECT_THROW(WizardScreenRenderer(0, 10), std::invalid_argument);
}

}  // namespace
}  // namespace ostnav::hmd
