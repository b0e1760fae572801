// A scene reads the eyes the SPAAM wizard saved: "eyes": {"spaam": {"file": "hmd-eyes.json"}}
// (calibration/spaam_eyes.h), and refuses a file with one eye or for another display size.
#include "calibration/spaam_eyes.h"
#include "calibration/spaam_session.h"
#include "core/config_reader.h"
#include "hmd_client/scene_config.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <string>

namespace ostnav::hmd {
namespace {

namespace fs = std::filesystem;

// The smallest scene: calibrated eyes from the wizard's file, nothing placed.
constexpr const char* kScene = R"({
  "eyes": { "width": 1280, "height": 1024, "spaam": { "file": "hmd-eyes.json" } },
  "transforms": {}
})";

SpaamCalibration Eye(const std::string& side, int width, int height) {
  SimulatedEye eye;
  eye.K << 1400, 0, 640.2, 0, 1402, 510.7, 0, 0, 1;
  eye.hmd_to_eye = FromRotationVector(Eigen::Vector3d(0.02, -0.05, 0.01),
                                      Eigen::Vector3d(side == "left" ? 44 : -20, 45, 70));
  return SpaamCalibration{side, width, height, eye.Matrix(), 1.0, 20};
}

class WizardSceneFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ostnav_wizard_scene_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(WizardSceneFile, TheSceneTakesBothEyesFromTheWizardsFile) {
  const std::string scene = kScene;
  SpaamEyes eyes;
  eyes.Set(Eye("left", 1280, 1024));
  eyes.point_in_front_in_hmd = {0, 0, 450};
  SaveSpaamEyes(dir_ / "hmd-eyes.json", eyes);
  // One eye only: the scene cannot draw the other; the error says which to calibrate.
  try {
    ParseSceneConfig(scene, dir_ / "scene.json");
    FAIL() << "a scene took a file with one eye";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--eye right"), std::string::npos) << e.what();
  }
  eyes.Set(Eye("right", 1280, 1024));
  SaveSpaamEyes(dir_ / "hmd-eyes.json", eyes);
  const SceneConfig config = ParseSceneConfig(scene, dir_ / "scene.json");
  ASSERT_TRUE(config.eyes.spaam_left && config.eyes.spaam_right);
  EXPECT_EQ(*config.eyes.spaam_left, Eye("left", 1280, 1024).matrix);
  EXPECT_EQ(*config.eyes.spaam_right, Eye("right", 1280, 1024).matrix);
  EXPECT_EQ(config.eyes.point_in_front_in_hmd, Eigen::Vector3d(0, 0, 450));
  // The OpenGL matrices come from the file's eyes.
  EXPECT_NO_THROW(EyesFromConfig(config.eyes));

  // Calibrated on another display: refused with both sizes.
  SpaamEyes other;
  other.Set(Eye("left", 1920, 1080));
  other.Set(Eye("right", 1920, 1080));
  SaveSpaamEyes(dir_ / "hmd-eyes.json", other);
  try {
    ParseSceneConfig(scene, dir_ / "scene.json");
    FAIL() << "a scene took eyes of another display";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("1920x1080"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1280x1024"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ostnav::hmd
