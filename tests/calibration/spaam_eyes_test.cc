// The two-eye calibration file the SPAAM wizard writes (calibration/spaam_eyes.h), the depth
// refusal of a one-depth session, and redoing an alignment (SpaamSession::Replace).
#include "calibration/spaam_eyes.h"
#include "calibration/spaam_session.h"

#include "core/config_reader.h"
#include "core/refused_input.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace ostnav {
namespace {

namespace fs = std::filesystem;

class SpaamEyesFile : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("ostnav_spaam_eyes_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

SimulatedEye TestEye(double x_mm) {
  SimulatedEye eye;
  eye.K << 1700, 0.5, 647.3, 0, 1705, 355.4, 0, 0, 1;
  eye.hmd_to_eye =
      FromRotationVector(Eigen::Vector3d(0.05, -0.08, 0.03), Eigen::Vector3d(x_mm, 45, 70));
  return eye;
}

SpaamCalibration Calibration(const std::string& eye, double x_mm) {
  SpaamCalibration c;
  c.eye = eye;
  c.width = 1280;
  c.height = 720;
  c.matrix = TestEye(x_mm).Matrix();
  c.rms_px = 1.25;
  c.alignments = 20;
  return c;
}

void Write(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
}

TEST_F(SpaamEyesFile, RoundTripsBothEyesExactlyAndKeepsThePreviousVersion) {
  SpaamEyes eyes;
  eyes.Set(Calibration("left", 44));
  eyes.point_in_front_in_hmd = {1.5, -20.25, 410};
  const fs::path file = dir_ / "hmd-eyes.json";
  EXPECT_FALSE(SaveSpaamEyes(file, eyes));  // nothing to keep yet
  eyes.Set(Calibration("right", -20));
  const auto kept = SaveSpaamEyes(file, eyes);
  ASSERT_TRUE(kept);
  EXPECT_EQ(kept->filename(), "hmd-eyes.json.1");

  const SpaamEyes loaded = LoadSpaamEyes(file);
  EXPECT_EQ(loaded.width, 1280);
  EXPECT_EQ(loaded.height, 720);
  ASSERT_TRUE(loaded.left && loaded.right);
  // Shortest round-trip numbers: exact.
  EXPECT_EQ(loaded.left->matrix, Calibration("left", 44).matrix);
  EXPECT_EQ(loaded.right->matrix, Calibration("right", -20).matrix);
  EXPECT_EQ(loaded.point_in_front_in_hmd, eyes.point_in_front_in_hmd);
  EXPECT_EQ(loaded.left->rms_px, 1.25);
  EXPECT_EQ(loaded.left->alignments, 20);
  // The kept version is the one-eye file written first.
  const SpaamEyes previous = LoadSpaamEyes(*kept);
  EXPECT_TRUE(previous.left);
  EXPECT_FALSE(previous.right);
}

TEST_F(SpaamEyesFile, RefusesAnEyeOfAnotherDisplaySize) {
  SpaamEyes eyes;
  eyes.Set(Calibration("left", 44));
  SpaamCalibration other = Calibration("right", -20);
  other.width = 1920;
  try {
    eyes.Set(other);
    FAIL() << "a 1920-wide eye was put beside a 1280-wide one";
  } catch (const RefusedInput& e) {
    EXPECT_NE(std::string(e.what()).find("1920x720"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(eyes.right);
}

TEST_F(SpaamEyesFile, BadFilesNameTheFieldAndTheReason) {
  const auto expect_error = [&](const std::string& text, const std::string& field,
                                const std::string& words) {
    const fs::path file = dir_ / "bad.json";
    Write(file, text);
    try {
      LoadSpaamEyes(file);
      FAIL() << "accepted: " << text;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  const std::string head =
      R"({"format": "ostnav-hmd-eyes", "version": 1, "width": 1280, "height": 720,
          "point_in_front_in_hmd": [0, 0, 400])";
  expect_error(head + "}", "left", "no eye");
  expect_error(head + R"(, "left": {"matrix": [1, 2, 3], "rms_px": 1, "alignments": 6}})",
               "left.matrix", "12 numbers");
  expect_error(head +
                   R"(, "left": {"matrix": [1,0,0,0, 0,1,0,0, 0,0,2,0], "rms_px": 1,
                      "alignments": 6}})",
               "left.matrix", "unit length");
  expect_error(R"({"format": "ostnav-hmd-eyes", "version": 2})", "version", "");
  expect_error(head + R"(, "left": {"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0], "rms_px": 1,
                      "alignments": 6}, "middle": {}})",
               "middle", "");
}

// One session of 20 alignments at the given depths (2 px pointing noise, 10 % depth jitter).
std::vector<SpaamAlignment> Session(const std::vector<double>& depths_mm, unsigned seed) {
  SpaamSessionOptions options;
  options.suggested_depths_mm = depths_mm;
  SpaamSession session("left", options);
  SimulatedSpaamUser user(TestEye(44), {}, seed);
  while (const auto target = session.CurrentTarget()) session.Accept(user.Align(*target));
  return session.alignments();
}

TEST(SpaamDepthSpread, AOneDepthSessionIsRefusedWithTheReasonAndANearFarOneIsSolved) {
  SpaamOptions options;
  options.min_depth_ratio = 1.6;
  // Held at about 400 mm, with the 10 % a hand wanders: not planar enough for the plane test,
  // but the depth test refuses it and says what to do.
  const std::vector<SpaamAlignment> one_depth = Session({400.0}, 3);
  EXPECT_NO_THROW(SolveSpaam(one_depth));  // the plane test alone lets it through
  try {
    SolveSpaam(one_depth, options);
    FAIL() << "a one-depth session was solved";
  } catch (const RefusedInput& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("one depth"), std::string::npos) << what;
    EXPECT_NE(what.find("near"), std::string::npos) << what;
  }
  const SpaamResult near_far = SolveSpaam(Session({250.0, 400.0, 550.0}, 3), options);
  ASSERT_EQ(near_far.depth_mm.size(), 20u);
  // The depths come out as the user held them (250 to 550 mm, +-10 %).
  for (double depth : near_far.depth_mm) {
    EXPECT_GT(depth, 250.0 * 0.9 - 5);
    EXPECT_LT(depth, 550.0 * 1.1 + 5);
  }
}

TEST(SpaamSessionReplace, RedoingAnOutlierReplacesItsPointForTheSameCrosshair) {
  SpaamSession session("left", SpaamSessionOptions{});
  SimulatedSpaamUser user(TestEye(44), {}, 5);
  while (const auto target = session.CurrentTarget()) session.Accept(user.Align(*target));
  // Alignment 7 was botched: the tip 30 mm off.
  const Eigen::Vector3d good = session.alignments()[7].point_in_hmd;
  session.Replace(7, good + Eigen::Vector3d(30, 0, 0));
  const SpaamResult botched = session.Solve();
  EXPECT_TRUE(botched.outlier[7]);
  const Eigen::Vector2d pixel = session.alignments()[7].pixel;
  session.Replace(7, good);
  EXPECT_EQ(session.alignments()[7].pixel, pixel);
  const SpaamResult redone = session.Solve();
  EXPECT_FALSE(redone.outlier[7]);
  EXPECT_LT(redone.rms_px, botched.rms_px);
  EXPECT_THROW(session.Replace(20, good), RefusedInput);
  EXPECT_THROW(session.Replace(-1, good), RefusedInput);
  EXPECT_THROW(session.Replace(0, Eigen::Vector3d(NAN, 0, 0)), RefusedInput);
}

}  // namespace
}  // namespace ostnav
