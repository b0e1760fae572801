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
  std::filesystem::remove(file);
}

}  // namespace
}  // namespace ostnav
