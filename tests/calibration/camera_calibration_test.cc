// Camera calibration from boards rendered by a known simulated camera (sim/camera/
// board_renderer.h: lens distortion, blur 0.8 px, sensor noise 2 grey levels, 16 views): the
// recovered focal lengths, principal point and the distortion's effect at the image corners against
// the truth; refusals; the intrinsics file.
#include "calibration/camera_calibration.h"
#include "calibration/calibration_board.h"
#include "core/config_reader.h"
#include "core/refused_input.h"
#include "sim/camera/board_renderer.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <random>

#include <unistd.h>

namespace ostnav::calibration {
namespace {

// A 640x480 camera, off-centre principal point, fx != fy, and barrel distortion of about 9 px at
// the image corners.
sim::SimCamera TrueCamera() {
  sim::SimCamera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = 610;
  camera.fy = 604;
  camera.cx = 324.3;
  camera.cy = 236.8;
  camera.distortion = {-0.12, 0.08, 0.0008, -0.0005, 0};
  return camera;
}

// Views spread over the image and tilted up to about 40 degrees in different directions: the
// board's centre at a random pixel within `spread` of the image centre (a fraction of the image
// size), at 330-520 mm.
std::vector<Rigid3> BoardPoses(const BoardSpec& board, const sim::SimCamera& camera, int count,
                               unsigned seed, double spread) {
  const std::vector<Eigen::Vector3d> points = BoardPoints(board);
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) centre += p;
  centre /= static_cast<double>(points.size());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::vector<Rigid3> poses;
  for (int i = 0; i < count; ++i) {
    const double depth = 425 + 95 * unit(rng);
    const double u = camera.width * (0.5 + spread * unit(rng));
    const double v = camera.height * (0.5 + spread * unit(rng));
    const Eigen::Vector3d where((u - camera.cx) / camera.fx * depth,
                                (v - camera.cy) / camera.fy * depth, depth);
    const Eigen::Matrix3d tilt =
        (Eigen::AngleAxisd(RadiansFromDegrees(40 * unit(rng)), Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(RadiansFromDegrees(40 * unit(rng)), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(RadiansFromDegrees(15 * unit(rng)), Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
    Rigid3 pose = Rigid3::Identity();
    pose.linear() = tilt;
    pose.translation() = where - tilt * centre;
    poses.push_back(pose);
  }
  return poses;
}

GrayImage ToImage(const sim::GrayImage& image) {
  GrayImage result;
  result.width = image.width;
  result.height = image.height;
  result.pixels = image.pixels;
  return result;
}

struct Outcome {
  CameraCalibrationResult result;
  int rendered = 0;
  int found = 0;
  double corner_error_px = 0;  // RMS of detected minus true pixels, over every detected point
  double render_s = 0, detect_s = 0;  // for the log only
};

Outcome CalibrateFromRenders(const std::string& board_text, int count, unsigned seed) {
  const BoardSpec board = ParseBoardSpec(board_text);
  const sim::SimCamera camera = TrueCamera();
  const sim::BoardRenderer renderer(camera, board);
  const std::vector<Eigen::Vector3d> points = BoardPoints(board);
  Outcome outcome;
  std::vector<CameraCalibrationView> views;
  double sum = 0;
  int n = 0;
  // ChArUco corners lie a square inside the board's edge: its views must reach further out (in
  // part) to cover the image corners, where the distortion is strongest.
  const double spread = board.kind == BoardKind::kCharuco ? 0.35 : 0.22;
  for (const Rigid3& pose : BoardPoses(board, camera, count, seed, spread)) {
    sim::RenderOptions options;
    options.seed = seed + outcome.rendered;
    const auto t0 = std::chrono::steady_clock::now();
    const sim::RenderedBoard rendered = renderer.Render(pose, options);
    const auto t1 = std::chrono::steady_clock::now();
    ++outcome.rendered;
    const BoardObservation found = DetectBoard(board, ToImage(rendered.image));
    const auto t2 = std::chrono::steady_clock::now();
    outcome.render_s += std::chrono::duration<double>(t1 - t0).count();
    outcome.detect_s += std::chrono::duration<double>(t2 - t1).count();
    if (!found.found) {
      std::cout << board_text << ": view " << outcome.rendered << " rejected: " << found.reason
                << "\n";
      continue;
    }
    ++outcome.found;
    CameraCalibrationView view;
    view.name = "view" + std::to_string(outcome.rendered);
    for (std::size_t i = 0; i < found.point_ids.size(); ++i) {
      view.board_points.push_back(points[found.point_ids[i]]);
      view.pixels.push_back(found.pixels[i]);
      // The true pixel of the same point.
      for (std::size_t t = 0; t < rendered.point_ids.size(); ++t)
        if (rendered.point_ids[t] == found.point_ids[i]) {
          sum += (rendered.pixels[t] - found.pixels[i]).squaredNorm();
          ++n;
        }
    }
    views.push_back(view);
  }
  outcome.corner_error_px = n > 0 ? std::sqrt(sum / n) : 0;
  outcome.result = CalibrateCamera(views, camera.width, camera.height);
  return outcome;
}

// How far the estimated model moves an image corner's ray by distortion, against the truth:
// the true ray through the corner pixel, projected by each model with and without distortion.
double WorstCornerDistortionError(const PinholeCamera& estimate, const sim::SimCamera& truth) {
  double worst = 0;
  const cv::Matx33d k(truth.fx, 0, truth.cx, 0, truth.fy, truth.cy, 0, 0, 1);
  for (const cv::Point2d corner :
       {cv::Point2d(0, 0), cv::Point2d(truth.width - 1, 0), cv::Point2d(0, truth.height - 1),
        cv::Point2d(truth.width - 1, truth.height - 1)}) {
    std::vector<cv::Point2d> ray;
    cv::undistortPoints(std::vector<cv::Point2d>{corner}, ray, k, truth.distortion);
    const Eigen::Vector3d point(ray[0].x, ray[0].y, 1);
    const Eigen::Vector2d true_shift =
        Eigen::Vector2d(corner.x, corner.y) -
        Eigen::Vector2d(truth.fx * point.x() + truth.cx, truth.fy * point.y() + truth.cy);
    const Eigen::Vector2d estimated_shift =
        estimate.Project(point) - Eigen::Vector2d(estimate.fx * point.x() + estimate.cx,
                                                  estimate.fy * point.y() + estimate.cy);
    worst = std::max(worst, (estimated_shift - true_shift).norm());
  }
  return worst;
}

// `corner_tolerance_px`: how far the estimated distortion may move the image corners' rays from
// the truth's (the corners lie outside every board point; extrapolated, not measured).
void ExpectRecovered(const Outcome& outcome, const char* board, double corner_tolerance_px) {
  const sim::SimCamera truth = TrueCamera();
  const PinholeCamera& c = outcome.result.camera;
  std::cout << board << ": " << outcome.found << " of " << outcome.rendered
            << " views found, corner error " << outcome.corner_error_px << " px, rms "
            << outcome.result.rms_px << " px; fx " << c.fx << " fy " << c.fy << " cx " << c.cx
            << " cy " << c.cy << " (standard errors " << outcome.result.principal_point_sd_px.x()
            << " " << outcome.result.principal_point_sd_px.y() << "); corner distortion error "
            << WorstCornerDistortionError(c, truth) << " px; distortion";
  for (double k : c.distortion) std::cout << " " << k;
  std::cout << "; worst view "
            << *std::max_element(outcome.result.per_image_px.begin(),
                                 outcome.result.per_image_px.end())
            << " px; render " << outcome.render_s << " s, detect " << outcome.detect_s << " s\n";
  EXPECT_GE(outcome.found, 15);  // of 16
  EXPECT_NEAR(c.fx, truth.fx, 0.005 * truth.fx);
  EXPECT_NEAR(c.fy, truth.fy, 0.005 * truth.fy);
  EXPECT_NEAR(c.cx, truth.cx, 2.0);
  EXPECT_NEAR(c.cy, truth.cy, 2.0);
  // OpenCV's standard errors of the principal point (for the pose covariance): given and small.
  EXPECT_GT(outcome.result.principal_point_sd_px.minCoeff(), 0.0);
  EXPECT_LT(outcome.result.principal_point_sd_px.maxCoeff(), 1.0);
  EXPECT_LT(WorstCornerDistortionError(c, truth), corner_tolerance_px);
  EXPECT_LT(outcome.result.rms_px, 0.3);
  EXPECT_EQ(outcome.result.per_image_px.size(), static_cast<std::size_t>(outcome.found));
}

TEST(CameraCalibration, RecoversTheCameraFromRenderedChessboards) {
  ExpectRecovered(CalibrateFromRenders("chessboard:9x6:22", 16, 11), "chessboard", 0.5);
}

TEST(CameraCalibration, RecoversTheCameraFromRenderedAprilTagGrids) {
  ExpectRecovered(CalibrateFromRenders("aprilgrid:6x4:30:9", 16, 21), "aprilgrid", 0.5);
}

TEST(CameraCalibration, RecoversTheCameraFromRenderedCharucoBoards) {
  // ChArUco corners stop a square inside the board's edge, so they reach the image corners less
  // often: measured 0.72 px there (0.18 and 0.12 px for the chessboard and the grid).
  ExpectRecovered(CalibrateFromRenders("charuco:8x6:28:20", 16, 31), "charuco", 1.0);
}

TEST(CameraCalibration, ABlankImageIsNotABoard) {
  GrayImage blank;
  blank.width = 640;
  blank.height = 480;
  blank.pixels.assign(640 * 480, 128);
  for (const char* board : {"chessboard:9x6:22", "aprilgrid:6x4:30:9", "charuco:8x6:28:20"}) {
    const BoardObservation o = DetectBoard(ParseBoardSpec(board), blank);
    EXPECT_FALSE(o.found) << board;
    EXPECT_FALSE(o.reason.empty()) << board;
  }
}

TEST(CameraCalibration, RefusesTooFewViewsAndTooLittleTilt) {
  const BoardSpec board = ParseBoardSpec("chessboard:9x6:22");
  const sim::SimCamera camera = TrueCamera();
  const std::vector<Eigen::Vector3d> points = BoardPoints(board);
  // Exact projections: every board facing the camera squarely, only shifted.
  std::vector<CameraCalibrationView> frontal;
  for (int i = 0; i < 12; ++i) {
    CameraCalibrationView view;
    view.name = "frontal" + std::to_string(i);
    const Eigen::Vector3d shift(-90 + 8 * i, -60 + 5 * i, 420 + 5 * i);
    PinholeCamera truth{camera.width, camera.height, camera.fx,        camera.fy,
                        camera.cx,    camera.cy,     camera.distortion};
    for (const Eigen::Vector3d& p : points) {
      view.board_points.push_back(p);
      view.pixels.push_back(truth.Project(p + shift));
    }
    frontal.push_back(view);
  }
  try {
    CalibrateCamera(frontal, camera.width, camera.height);
    FAIL() << "frontal views accepted";
  } catch (const RefusedInput& e) {
    EXPECT_NE(std::string(e.what()).find("same angle"), std::string::npos) << e.what();
  }
  const std::vector<CameraCalibrationView> few(frontal.begin(), frontal.begin() + 4);
  try {
    CalibrateCamera(few, camera.width, camera.height);
    FAIL() << "4 views accepted";
  } catch (const RefusedInput& e) {
    EXPECT_NE(std::string(e.what()).find("4 views"), std::string::npos) << e.what();
  }
}

TEST(CameraCalibration, BoardTextsAreCheckedWithAReason) {
  EXPECT_EQ(ParseBoardSpec("chessboard:9x6:25").columns, 9);
  EXPECT_EQ(ParseBoardSpec("charuco:8x6:28:20:DICT_4X4_50").dictionary, "DICT_4X4_50");
  EXPECT_DOUBLE_EQ(ParseBoardSpec("aprilgrid:6x4:30:9").spacing_mm, 9);
  for (const char* bad :
       {"chessboard:9x6", "chessboard:9x9:25", "chessboard:9x6:-1", "charuco:8x6:20:28",
        "charuco:8x6:28:20:DICT_NONE", "aprilgrid:6x4:30:1", "dots:4x4:10", "chessboard:1x6:25"})
    EXPECT_THROW(ParseBoardSpec(bad), std::invalid_argument) << bad;
  EXPECT_EQ(ToString(ParseBoardSpec("aprilgrid:6x4:30:9")), "aprilgrid:6x4:30:9");
}

TEST(CameraCalibration, TheIntrinsicsFileReadsBackAndKeepsThePreviousVersion) {
  CameraCalibrationResult result;
  result.camera = {640, 480, 610.5, 604.25, 324.3, 236.8, {-0.12, 0.08, 0.001, 0, 0.01}};
  result.rms_px = 0.11;
  result.per_image_px = {0.1, 0.12};
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("ostnav_intrinsics_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path file = dir / "camA.json";
  EXPECT_FALSE(SaveIntrinsics(file, result).has_value());
  const PinholeCamera read = LoadIntrinsics(file);
  EXPECT_EQ(read.fx, 610.5);
  EXPECT_EQ(read.fy, 604.25);
  EXPECT_EQ(read.distortion, result.camera.distortion);
  EXPECT_EQ(read.width, 640);
  result.camera.fx = 611;
  const auto kept = SaveIntrinsics(file, result);
  ASSERT_TRUE(kept.has_value());
  EXPECT_EQ(kept->filename(), "camA.json.1");
  EXPECT_EQ(LoadIntrinsics(*kept).fx, 610.5);
  EXPECT_EQ(LoadIntrinsics(file).fx, 611);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ostnav::calibration
