// The camera calibration capture (server/capture/camera_calibration_capture.h) on frames of a
// chessboard rendered by the simulator's board renderer through a known camera: which views are
// taken (a new tilt or a new image region) and which are redundant, the coverage, the intrinsics
// it solves against that camera, and the reasons it refuses.
#include "server/capture/camera_calibration_capture.h"

#include "core/refused_input.h"
#include "sim/camera/board_renderer.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <future>
#include <string>
#include <vector>

namespace ostnav::server {
namespace {

constexpr double kPi = 3.14159265358979323846;

sim::SimCamera TrueCamera() {
  sim::SimCamera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = 600;
  camera.fy = 604;
  camera.cx = 322.5;
  camera.cy = 236.0;
  camera.distortion = {-0.12, 0.08, 0.0, 0.0, 0.0};
  return camera;
}

const calibration::BoardSpec& Board() {
  static const calibration::BoardSpec board = calibration::ParseBoardSpec("chessboard:9x6:25");
  return board;
}

// The board (9x6 inner corners of 25 mm, centre at (100, 62.5) in its frame) with its centre at
// (x, y, z) in the camera frame, tilted by (about_x, about_y) degrees, facing the camera.
Rigid3 BoardToCamera(double x, double y, double z, double about_x_deg, double about_y_deg) {
  Rigid3 centre_to_camera =
      FromRotationVector(Eigen::Vector3d(about_x_deg * kPi / 180, about_y_deg * kPi / 180, 0),
                         Eigen::Vector3d(x, y, z));
  Rigid3 board_to_centre = Rigid3::Identity();
  board_to_centre.translation() = Eigen::Vector3d(-100, -62.5, 0);
  return centre_to_camera * board_to_centre;
}

class CameraCaptureTest : public ::testing::Test {
 protected:
  CameraImage Render(const Rigid3& board_to_camera, unsigned seed = 1) {
    sim::RenderOptions options;
    options.supersampling = 2;
    options.blur_sigma_px = 0.7;
    options.noise_sigma_grey = 2;
    options.seed = seed;
    const sim::RenderedBoard view = renderer_.Render(board_to_camera, options);
    CameraImage image;
    image.width = view.image.width;
    image.height = view.image.height;
    image.pixels = view.image.pixels;
    image.timestamp_s = ++time_s_;
    return image;
  }
  // Hands a frame to the capture and waits until it has been looked at (bounded).
  void Feed(CameraCalibrationCapture& capture, const CameraImage& image) {
    capture.OnImage(image);
    ASSERT_TRUE(capture.WaitIdle(10.0));
  }
  CameraCaptureSpec Spec(int views) const {
    CameraCaptureSpec spec;
    spec.camera = "CamA";
    spec.board = Board();
    spec.wanted_views = views;
    // A rough guess of the camera, as the server's old intrinsics file would be.
    spec.guess.fx = spec.guess.fy = 560;
    spec.guess.cx = 320;
    spec.guess.cy = 240;
    return spec;
  }

  sim::BoardRenderer renderer_{TrueCamera(), Board()};
  double time_s_ = 0;
};

// The same pose again is redundant; a 15 degree turn or a shift of a third of the image is new;
// a 5 degree turn with a small shift is not.
TEST_F(CameraCaptureTest, TakesOnlyViewsWithANewTiltOrRegion) {
  CameraCalibrationCapture capture(Spec(15), nullptr);
  Feed(capture, Render(BoardToCamera(0, 0, 600, 0, 0)));
  Feed(capture, Render(BoardToCamera(0, 0, 600, 0, 0), 2));
  CameraCaptureProgress progress = capture.Progress();
  EXPECT_EQ(progress.frames, 2);
  EXPECT_EQ(progress.taken, 1);
  EXPECT_EQ(progress.redundant, 1);
  EXPECT_TRUE(progress.board_seen);

  Feed(capture, Render(BoardToCamera(0, 0, 600, 15, 0)));      // turned: new
  Feed(capture, Render(BoardToCamera(10, 5, 600, 20, 0)));     // 5 degrees and 10 mm more: not
  Feed(capture, Render(BoardToCamera(-130, -90, 600, 0, 0)));  // the top-left region: new
  progress = capture.Progress();
  EXPECT_EQ(progress.taken, 3);
  EXPECT_EQ(progress.redundant, 2);
  // The tilt spread of the taken views: 15 degrees (the guess's focal length is 7 % off, which
  // moves the estimated normals by a degree or so).
  EXPECT_NEAR(progress.tilt_spread_deg, 15.0, 2.0);
  EXPECT_EQ(progress.coverage[4], 2);  // two views about the centre
  EXPECT_EQ(progress.coverage[0], 1);  // one in the top-left region
  EXPECT_EQ(progress.coverage[0] + progress.coverage[4], 3);
}

// A frame without the board is counted with the detector's reason, and a capture that never saw
// the board refuses with a message that says so.
TEST_F(CameraCaptureTest, BoardNeverSeenIsRefusedWithTheReason) {
  CameraCalibrationCapture capture(Spec(10), nullptr);
  // The board's back to the camera: the image shows only the background.
  const Rigid3 away = BoardToCamera(0, 0, 600, 0, 0) *
                      FromRotationVector(Eigen::Vector3d(0, kPi, 0), Eigen::Vector3d(200, 0, 0));
  for (int i = 0; i < 3; ++i) Feed(capture, Render(away, static_cast<unsigned>(i + 1)));
  const CameraCaptureProgress progress = capture.Progress();
  EXPECT_EQ(progress.frames, 3);
  EXPECT_EQ(progress.not_found, 3);
  EXPECT_FALSE(progress.board_seen);
  EXPECT_NE(progress.last_reason.find("no chessboard of 9x6"), std::string::npos)
      << progress.last_reason;
  try {
    capture.Finish();
    FAIL() << "a capture without the board must be refused";
  } catch (const RefusedInput& refused) {
    const std::string what = refused.what();
    EXPECT_NE(what.find("the board chessboard:9x6:25 was not found in any of the 3 frames of CamA"),
              std::string::npos)
        << what;
  }
}

TEST_F(CameraCaptureTest, NoFrameIsRefused) {
  CameraCalibrationCapture capture(Spec(10), nullptr);
  EXPECT_THROW(
      {
        try {
          capture.Finish();
        } catch (const RefusedInput& refused) {
          EXPECT_NE(std::string(refused.what()).find("no frame arrived from camera CamA"),
                    std::string::npos);
          throw;
        }
      },
      RefusedInput);
}

// Twelve views at new tilts and regions: the solved camera is the renderer's within the
// tolerances below, and each view is written as a PNG for offline use.
TEST_F(CameraCaptureTest, SolvesTheRenderedCamera) {
  const std::filesystem::path folder =
      std::filesystem::temp_directory_path() / "ostnav_camera_capture_test_views";
  std::filesystem::remove_all(folder);
  CameraCaptureSpec spec = Spec(12);
  spec.images_folder = folder;
  CameraCalibrationCapture capture(spec, nullptr);
  const double xs[3] = {-95, 0, 95}, ys[3] = {-60, 0, 60};
  const double tilts[8][2] = {{30, 0},  {0, 30},   {-30, 0},  {0, -30},
                              {25, 25}, {-25, 25}, {25, -25}, {-25, -25}};
  for (int i = 0; i < 16 && !capture.Progress().complete(); ++i) {
    const int cell = (i * 4) % 9;
    Feed(capture, Render(BoardToCamera(xs[cell % 3], ys[cell / 3], i % 2 == 0 ? 680 : 560,
                                       tilts[i % 8][0], tilts[i % 8][1]),
                         static_cast<unsigned>(i + 1)));
  }
  ASSERT_TRUE(capture.Progress().complete());
  const CameraCaptureResult result = capture.Finish();
  const calibration::PinholeCamera& k = result.calibration.camera;
  EXPECT_EQ(result.width, 640);
  EXPECT_EQ(result.height, 480);
  EXPECT_TRUE(result.acceptable);
  EXPECT_LT(result.calibration.rms_px, 0.3);
  EXPECT_NEAR(k.fx, 600, 3.0);
  EXPECT_NEAR(k.fy, 604, 3.0);
  EXPECT_NEAR(k.cx, 322.5, 2.0);
  EXPECT_NEAR(k.cy, 236.0, 2.0);
  ASSERT_EQ(k.distortion.size(), 5u);
  // k1 trades with k2 and k3 outside the region the boards covered: within 0.03.
  EXPECT_NEAR(k.distortion[0], -0.12, 0.03);
  EXPECT_GE(result.calibration.tilt_spread_deg, 40.0);
  for (int i = 1; i <= 12; ++i) {
    const std::string name = i < 10 ? "view_0" + std::to_string(i) : "view_" + std::to_string(i);
    EXPECT_TRUE(std::filesystem::exists(folder / (name + ".png"))) << name;
  }
  std::filesystem::remove_all(folder);
}

// Reads a FIFO until its writer has written and closed it (bounded by timeout_s): opened without
// blocking, so a writer that never comes cannot hang the test.
std::string DrainFifo(const std::filesystem::path& fifo, double timeout_s) {
  const int fd = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  if (fd < 0) return {};
  std::string bytes;
  char buffer[65536];
  for (int waited_ms = 0; waited_ms < timeout_s * 1000;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n > 0) {
      bytes.append(buffer, static_cast<std::size_t>(n));
    } else if (n == 0 && !bytes.empty()) {
      break;  // the writer closed it
    } else {
      ::usleep(5000);  // no writer yet (0), or nothing written yet (EAGAIN)
      waited_ms += 5;
    }
  }
  ::close(fd);
  return bytes;
}

cv::Mat PixelsOf(const CameraImage& image) {
  return cv::Mat(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.pixels.data()))
      .clone();
}

// The PNG of a taken view is written without the lock the camera thread takes: while the worker
// is stuck writing view_01.png (a FIFO nobody reads yet), the camera thread still hands over
// frames and progress still answers. Then both views' files are whole, named as before, and hold
// the frames' pixels.
TEST_F(CameraCaptureTest, AViewBeingWrittenDoesNotHoldUpTheCameraThread) {
  const std::filesystem::path folder = std::filesystem::temp_directory_path() /
                                       ("ostnav_camera_capture_png_" + std::to_string(::getpid()));
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  ASSERT_EQ(::mkfifo((folder / "view_01.png").c_str(), 0600), 0);
  CameraCaptureSpec spec = Spec(12);
  spec.images_folder = folder;
  const CameraImage first = Render(BoardToCamera(0, 0, 600, 0, 0));
  const CameraImage second = Render(BoardToCamera(0, 0, 600, 20, 0));  // turned: a new view
  {
    CameraCalibrationCapture capture(spec, nullptr);
    capture.OnImage(first);
    // As the camera thread: once the first view is taken (its PNG now being written), hand over
    // the next frame. Bounded: 10 s for the board search of one frame.
    auto camera_thread = std::async(std::launch::async, [&] {
      for (int i = 0; i < 1000 && capture.Progress().taken < 1; ++i) ::usleep(10000);
      capture.OnImage(second);
      return capture.Progress().taken;
    });
    const bool returned =
        camera_thread.wait_for(std::chrono::seconds(10)) == std::future_status::ready;
    const std::string first_png = DrainFifo(folder / "view_01.png", 10.0);  // lets the write end
    EXPECT_TRUE(returned) << "the camera thread waited while a view's PNG was written";
    EXPECT_EQ(camera_thread.get(), 1);
    ASSERT_TRUE(capture.WaitIdle(10.0));
    EXPECT_EQ(capture.Progress().taken, 2);

    const cv::Mat decoded = cv::imdecode(
        std::vector<std::uint8_t>(first_png.begin(), first_png.end()), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(decoded.empty()) << first_png.size() << " bytes are not a whole PNG";
    EXPECT_EQ(cv::norm(decoded, PixelsOf(first), cv::NORM_INF), 0.0);
  }
  const cv::Mat second_png = cv::imread((folder / "view_02.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(second_png.empty());
  EXPECT_EQ(cv::norm(second_png, PixelsOf(second), cv::NORM_INF), 0.0);
  std::filesystem::remove_all(folder);
}

}  // namespace
}  // namespace ostnav::server
