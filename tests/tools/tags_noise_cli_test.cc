// ostnav-tags noise end to end: a technician's folder of images of a four-tag plate, rendered by
// the simulated camera (seeded), and the plate's tag layout file; the built program measures the
// camera's corner noise from the residuals of its pose fits (pixel_noise_estimator.h). How close
// that is to the corners' true error is checked in tests/server/camera_pixel_noise_test.cc; here:
// the program's answer, its degrees of freedom, the config line, and its refusals.
#include "sim/camera/tag_renderer.h"
#include "tests/support/live_processes.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

namespace ostnav {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

constexpr double kPi = 3.14159265358979323846;
const char* kIntrinsicArguments = "--fx 1000 --fy 1000 --cx 639.5 --cy 359.5";

// A 120 mm plate with four 40 mm tags at (+-35, +-35) mm, as the layout file says.
constexpr const char* kLayoutJson = R"({"body": "Plate", "family": "tag36h11", "tags": [
  {"id": 10, "size_mm": 40, "translation_mm": [-35, -35, 0], "rotation_deg": [0, 0, 0]},
  {"id": 11, "size_mm": 40, "translation_mm": [-35, 35, 0], "rotation_deg": [0, 0, 0]},
  {"id": 12, "size_mm": 40, "translation_mm": [35, -35, 0], "rotation_deg": [0, 0, 0]},
  {"id": 13, "size_mm": 40, "translation_mm": [35, 35, 0], "rotation_deg": [0, 0, 0]}]})";

using Outcome = test::ProgramOutcome;

using test::ReadFile;

class TagsNoiseCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ostnav_tags_noise_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "images");
    std::ofstream(dir_ / "plate.json") << kLayoutJson;
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  Outcome Run(const std::string& arguments) const {
    return test::RunProgram("ostnav-tags " + arguments, dir_ / "tags", 120);
  }

  // `count` views of the plate at 450-700 mm, tilted 15-40 degrees, with the renderer's default
  // blur (0.8 px) and noise (2 grey levels).
  void RenderViews(int count) const {
    sim::SimCamera camera;
    camera.width = 1280;
    camera.height = 720;
    camera.fx = camera.fy = 1000;
    camera.cx = 639.5;
    camera.cy = 359.5;
    sim::TagRenderer renderer(camera);
    std::mt19937_64 rng(31);
    std::uniform_real_distribution<double> tilt(15, 40), azimuth(0, 2 * kPi), distance(450, 700);
    for (int k = 0; k < count; ++k) {
      sim::SimTagBody plate;
      plate.name = "Plate";
      for (int id = 10; id < 14; ++id) {
        const double x = id < 12 ? -35 : 35, y = id % 2 == 0 ? -35 : 35;
        plate.tags.push_back({id, 40, FromRotationVector({0, 0, 0}, {x, y, 0})});
      }
      const double az = azimuth(rng), angle = tilt(rng) * kPi / 180;
      plate.body_to_camera = FromRotationVector(
          Eigen::Vector3d(std::cos(az), std::sin(az), 0) * angle, {0, 0, distance(rng)});
      sim::RenderOptions options;
      options.seed = 100 + k;
      const sim::RenderedFrame frame = renderer.Render({plate}, options);
      const cv::Mat mat(frame.image.height, frame.image.width, CV_8U,
                        const_cast<std::uint8_t*>(frame.image.pixels.data()));
      char name[32];
      std::snprintf(name, sizeof name, "images/view%02d.png", k);
      ASSERT_TRUE(cv::imwrite(Path(name), mat));
    }
  }

  fs::path dir_;
};

TEST_F(TagsNoiseCli, MeasuresTheCornerNoiseOfAFolderOfViewsAndPrintsTheConfigLine) {
  RenderViews(10);
  const std::string arguments = "noise --images " + Path("images") + " " + kIntrinsicArguments +
                                " --layout " + Path("plate.json");
  const Outcome o = Run(arguments + " --json");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const Json json = Json::parse(o.out);
  EXPECT_EQ(json["images"], 10);
  EXPECT_EQ(json["fits"], 10);  // one plate per view, all four tags seen
  EXPECT_DOUBLE_EQ(json["degrees_of_freedom"].get<double>(), 10 * 26);
  EXPECT_TRUE(json["usable"].get<bool>());
  const double sigma = json["pixel_noise_px"];
  // The detector's corners on these renders err by 0.06-0.09 px RMS (the server test measures
  // the truth); far below the 0.25 px default.
  EXPECT_GT(sigma, 0.04);
  EXPECT_LT(sigma, 0.12);
  EXPECT_LT(json["confidence_95_px"][0].get<double>(), sigma);
  EXPECT_GT(json["confidence_95_px"][1].get<double>(), sigma);
  ASSERT_EQ(json["per_image"].size(), 10u);
  EXPECT_EQ(json["per_image"][0]["tags"], 4);

  const Outcome text = Run(arguments);
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("\"pixel_noise_px\": "), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("95 %"), std::string::npos) << text.out;
}

TEST_F(TagsNoiseCli, TooFewFitsOrAWrongCommandLineAreRefusedWithTheReason) {
  RenderViews(2);  // 52 degrees of freedom: not enough
  const std::string images = " --images " + Path("images") + " " + kIntrinsicArguments;
  const Outcome few = Run("noise" + images + " --layout " + Path("plate.json"));
  EXPECT_EQ(few.exit_code, 1);
  EXPECT_NE(few.err.find("too few pose fits"), std::string::npos) << few.err;
  EXPECT_NE(few.err.find("52 degrees of freedom"), std::string::npos) << few.err;

  const Outcome both =
      Run("noise" + images + " --layout " + Path("plate.json") + " --tag-size-mm 40");
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_NE(both.err.find("either --layout"), std::string::npos) << both.err;

  const Outcome no_folder =
      Run("noise --images " + Path("nowhere") + " " + kIntrinsicArguments + " --tag-size-mm 40");
  EXPECT_EQ(no_folder.exit_code, 1);
  EXPECT_NE(no_folder.err.find("nowhere"), std::string::npos) << no_folder.err;

  std::ofstream(Path("bad.json")) << R"({"body": "Plate", "tags": []})";
  const Outcome bad_layout = Run("noise" + images + " --layout " + Path("bad.json"));
  EXPECT_EQ(bad_layout.exit_code, 1);
  EXPECT_NE(bad_layout.err.find("bad.json"), std::string::npos) << bad_layout.err;
}

}  // namespace
}  // namespace ostnav
