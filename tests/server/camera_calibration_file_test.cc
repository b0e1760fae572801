// The intrinsics file `ostnav-calibrate camera` writes (calibration/camera_calibration.h) is read
// by the server's loader (server/devices/camera/camera_intrinsics.h), every number intact.
#include "calibration/camera_calibration.h"
#include "server/devices/camera/camera_intrinsics.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>

namespace ostnav {
namespace {

TEST(CameraCalibrationFile, TheServerReadsWhatTheCalibrationWrites) {
  calibration::CameraCalibrationResult result;
  result.camera = {
      1920, 1080, 1400.25, 1399.5, 959.75, 540.125, {-0.021, 0.0105, 1e-4, -2e-4, 0.003}};
  result.rms_px = 0.137;
  result.per_image_px = {0.12, 0.15, 0.14};
  result.principal_point_sd_px = Eigen::Vector2d(0.375, 0.25);
  const std::filesystem::path file = std::filesystem::temp_directory_path() /
                                     ("ostnav_intrinsics_" + std::to_string(::getpid()) + ".json");
  calibration::SaveIntrinsics(file, result);
  const server::CameraIntrinsics read = server::LoadCameraIntrinsics(file);
  EXPECT_EQ(read.fx, 1400.25);
  EXPECT_EQ(read.fy, 1399.5);
  EXPECT_EQ(read.cx, 959.75);
  EXPECT_EQ(read.cy, 540.125);
  EXPECT_EQ(read.distortion, result.camera.distortion);
  EXPECT_EQ(read.rms_px, 0.137);
  EXPECT_EQ(read.per_image_px, result.per_image_px);
  EXPECT_EQ(read.width, 1920);
  EXPECT_EQ(read.height, 1080);
  EXPECT_EQ(read.cx_sd_px, 0.375);
  EXPECT_EQ(read.cy_sd_px, 0.25);
  std::filesystem::remove(file);
}

// The principal point's standard errors are optional (files written before them still load, as
// none) and checked when given; the server's own writer keeps them.
TEST(CameraCalibrationFile, PrincipalPointStandardErrorsAreOptionalAndChecked) {
  const std::string old_file = R"({"fx": 600, "fy": 600, "cx": 320, "cy": 240})";
  const server::CameraIntrinsics old = server::ParseCameraIntrinsics(old_file, "old.json");
  EXPECT_EQ(old.cx_sd_px, 0);
  EXPECT_EQ(old.cy_sd_px, 0);

  const std::string with =
      R"({"fx": 600, "fy": 600, "cx": 320, "cy": 240, "principal_point_sd_px": [0.5, 0.25]})";
  const server::CameraIntrinsics read = server::ParseCameraIntrinsics(with, "cam.json");
  EXPECT_EQ(read.cx_sd_px, 0.5);
  EXPECT_EQ(read.cy_sd_px, 0.25);
  const server::CameraIntrinsics again =
      server::ParseCameraIntrinsics(server::FormatCameraIntrinsics(read), "again.json");
  EXPECT_EQ(again.cx_sd_px, 0.5);
  EXPECT_EQ(again.cy_sd_px, 0.25);

  for (const char* bad :
       {R"("principal_point_sd_px": [0.5])", R"("principal_point_sd_px": [0.5, -1])",
        R"("principal_point_sd_px": [0.5, 0.2, 0.1])"}) {
    const std::string text =
        std::string(R"({"fx": 600, "fy": 600, "cx": 320, "cy": 240, )") + bad + "}";
    try {
      server::ParseCameraIntrinsics(text, "bad.json");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const std::exception& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("bad.json"), std::string::npos) << message;
      EXPECT_NE(message.find("principal_point_sd_px"), std::string::npos) << message;
    }
  }
}

}  // namespace
}  // namespace ostnav
