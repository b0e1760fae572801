// ostnav-tags end to end: images rendered by the simulated camera (sim/camera) with exact ground
// truth, written as PNG, read back by the built program as a technician would run it; its ids,
// corners and poses checked against the truth. Also a blank image and an unreadable file.
#include "sim/camera/tag_renderer.h"
#include "tests/support/live_processes.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <Eigen/Geometry>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace ostnav {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

constexpr double kPi = 3.14159265358979323846;

using Outcome = test::ProgramOutcome;

using test::ReadFile;

// A 1280x720 webcam-like camera with mild barrel distortion.
sim::SimCamera Camera() {
  sim::SimCamera camera;
  camera.width = 1280;
  camera.height = 720;
  camera.fx = 1000;
  camera.fy = 1002;
  camera.cx = 641.3;
  camera.cy = 358.2;
  camera.distortion = {-0.05, 0.02, 0.0005, -0.0003, 0};
  return camera;
}

const char* kIntrinsicArguments =
    "--fx 1000 --fy 1002 --cx 641.3 --cy 358.2 --distortion -0.05,0.02,0.0005,-0.0003,0";

Rigid3 Pose(const Eigen::Vector3d& rotation_deg, const Eigen::Vector3d& translation_mm) {
  return FromRotationVector(rotation_deg * (kPi / 180), translation_mm);
}

class TagsCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ostnav_tags_cli_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  Outcome Run(const std::string& arguments) const {
    return test::RunProgram("ostnav-tags " + arguments, dir_ / "tags", 120);
  }

  void WritePng(const sim::GrayImage& image, const std::string& name) const {
    const cv::Mat mat(image.height, image.width, CV_8U,
                      const_cast<std::uint8_t*>(image.pixels.data()));
    ASSERT_TRUE(cv::imwrite(Path(name), mat));
  }

  fs::path dir_;
};

TEST_F(TagsCli, IdsCornersAndPosesMatchTheRenderedTruth) {
  sim::SimTagBody plate;
  plate.name = "Plate";
  plate.tags.push_back({3, 40, Pose({0, 0, 0}, {-60, 0, 0})});
  plate.tags.push_back({21, 40, Pose({0, 0, 20}, {60, 10, 0})});
  plate.body_to_camera = Pose({10, 30, 5}, {-20, 15, 520});
  sim::TagRenderer renderer(Camera());
  sim::RenderOptions options;  // blur 0.8 px, noise 2 grey levels
  const sim::RenderedFrame frame = renderer.Render({plate}, options);
  WritePng(frame.image, "tags.png");

  const Outcome o =
      Run("detect " + Path("tags.png") + " " + kIntrinsicArguments + " --tag-size-mm 40 --json");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const Json json = Json::parse(o.out);
  std::map<int, Json> found;
  for (const Json& tag : json.at("tags")) found[tag.at("id").get<int>()] = tag;
  ASSERT_EQ(found.size(), 2u) << o.out;
  for (const sim::TagTruth& truth : frame.tags) {
    ASSERT_TRUE(found.count(truth.id)) << "tag " << truth.id << " not found";
    const Json& tag = found[truth.id];
    double worst_corner_px = 0;
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector2d corner(tag.at("corners_px").at(i).at(0).get<double>(),
                                   tag.at("corners_px").at(i).at(1).get<double>());
      worst_corner_px = std::max(worst_corner_px, (corner - truth.corners_px[i]).norm());
    }
    EXPECT_LT(worst_corner_px, 0.3) << "tag " << truth.id;
    const Eigen::Vector3d translation(tag.at("translation_mm").at(0).get<double>(),
                                      tag.at("translation_mm").at(1).get<double>(),
                                      tag.at("translation_mm").at(2).get<double>());
    const Json& q = tag.at("quaternion_wxyz");
    const Eigen::Quaterniond rotation(q.at(0).get<double>(), q.at(1).get<double>(),
                                      q.at(2).get<double>(), q.at(3).get<double>());
    const double error_mm = (translation - truth.tag_to_camera.translation()).norm();
    const double error_deg =
        Eigen::AngleAxisd(rotation.toRotationMatrix().transpose() * truth.tag_to_camera.linear())
            .angle() *
        180 / kPi;
    EXPECT_LT(error_mm, 1.0) << "tag " << truth.id;
    EXPECT_LT(error_deg, 1.0) << "tag " << truth.id;
    EXPECT_NE(tag.at("pose_choice").get<std::string>(), "ambiguous") << "tag " << truth.id;
    std::cout << "tag " << truth.id << ": corners within " << worst_corner_px << " px, pose "
              << error_mm << " mm, " << error_deg << " deg\n";
  }
}

TEST_F(TagsCli, ABlankImageHasNoTagsAndExitsZero) {
  sim::TagRenderer renderer(Camera());
  WritePng(renderer.Render({}, sim::RenderOptions{}).image, "blank.png");
  const Outcome o =
      Run("detect " + Path("blank.png") + " " + kIntrinsicArguments + " --tag-size-mm 40 --json");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const Json json = Json::parse(o.out);
  ASSERT_TRUE(json.at("tags").is_array());
  EXPECT_TRUE(json.at("tags").empty());
}

TEST_F(TagsCli, AnUnreadableFileExitsOneWithTheReason) {
  std::ofstream(Path("not-an-image.png")) << "this is text, not a PNG";
  const Outcome o = Run("detect " + Path("not-an-image.png") + " " + kIntrinsicArguments +
                        " --tag-size-mm 40 --json");
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_NE(o.err.find("not-an-image.png"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("cannot read"), std::string::npos) << o.err;

  const Outcome missing =
      Run("detect " + Path("missing.png") + " " + kIntrinsicArguments + " --tag-size-mm 40 --json");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("missing.png"), std::string::npos) << missing.err;
}

}  // namespace
}  // namespace ostnav
