// Scenario cameras and tag bodies (sim/scenario.h, sim/camera_scene.h): parsing with the
// file/field/reason errors, camera-only tools kept away from the NDI device, tag bodies moving
// with their tools, and the demo room's two cameras seeing every tag.
#include "core/config_reader.h"
#include "sim/camera/tag_renderer.h"
#include "sim/camera_scene.h"
#include "sim/ndi_device.h"
#include "sim/scenario.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

namespace ostnav::sim {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr double kPi = 3.14159265358979323846;

// A scratch folder with a one-tag layout beside the scenario.
class CameraScenario : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ostnav_camera_scenario_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::create_directories(dir_);
    std::ofstream(dir_ / "plate-tags.json")
        << R"({"body": "Plate", "tags": [{"id": 7, "size_mm": 40, "translation_mm": [0, 0, 0],
                                          "rotation_deg": [0, 0, 0]}]})";
  }
  void TearDown() override { fs::remove_all(dir_); }

  Scenario Parse(const std::string& text) const { return ParseScenario(text, dir_ / "s.json"); }
  // The ConfigError's text, or "" when the scenario parses.
  std::string Problem(const std::string& text) const {
    try {
      Parse(text);
      return "";
    } catch (const ConfigError& e) {
      return e.what();
    }
  }

  fs::path dir_;
};

// A camera at the room origin looking along +z, a camera-only plate 500 mm in front of it.
const char* kOneCamera = R"({
  "tracker": {"model": "vicra"},
  "tools": [
    {"name": "Reference", "rom": "8700339.rom",
     "motion": {"type": "static", "pose": {"translation_mm": [0, 0, -900]}}},
    {"name": "Plate",
     "motion": {"type": "sweep", "from": {"translation_mm": [0, 0, 500]},
                "to": {"translation_mm": [40, 0, 500]}, "period_s": 2}}
  ],
  "cameras": [{"name": "CamA", "pose": {"translation_mm": [0, 0, 0]},
               "width": 640, "height": 480, "fx": 600, "fy": 600, "cx": 319.5, "cy": 239.5,
               "rate_hz": 10, "igtl_port": 0,
               "occluders": [{"rect_px": [0, 0, 639, 479], "during": [[1.0, 1.5]]}]}],
  "tag_bodies": [{"tool": "Plate", "layout": "plate-tags.json"}]
})";

TEST_F(CameraScenario, CamerasTagBodiesAndCameraOnlyToolsAreRead) {
  const Scenario scenario = Parse(kOneCamera);
  ASSERT_EQ(scenario.tools.size(), 1u);  // the NDI device knows only the Reference
  EXPECT_EQ(scenario.tools[0].name, "Reference");
  ASSERT_EQ(scenario.camera_only_tools.size(), 1u);
  EXPECT_EQ(scenario.camera_only_tools[0].name, "Plate");
  ASSERT_EQ(scenario.cameras.size(), 1u);
  const ScenarioCamera& camera = scenario.cameras[0];
  EXPECT_EQ(camera.name, "CamA");
  EXPECT_EQ(camera.intrinsics.width, 640);
  EXPECT_DOUBLE_EQ(camera.intrinsics.cy, 239.5);
  EXPECT_DOUBLE_EQ(camera.rate_hz, 10);
  EXPECT_DOUBLE_EQ(camera.blur_px, 0.8);  // the defaults
  EXPECT_DOUBLE_EQ(camera.noise_grey, 2);
  ASSERT_EQ(camera.occluders.size(), 1u);
  EXPECT_FALSE(camera.occluders[0].ActiveAt(0.5));
  EXPECT_TRUE(camera.occluders[0].ActiveAt(1.2));
  ASSERT_EQ(scenario.tag_bodies.size(), 1u);
  EXPECT_EQ(scenario.tag_bodies[0].layout.tags.at(0).id, 7);

  // The NDI device reports only its own tool.
  NdiDevice device(scenario);
  EXPECT_EQ(device.scenario().tools.size(), 1u);
}

TEST_F(CameraScenario, TagBodiesMoveWithTheirToolsInTheCameraFrame) {
  const Scenario scenario = Parse(kOneCamera);
  for (double t : {0.0, 0.5, 1.0}) {
    const std::vector<SimTagBody> bodies = TagBodiesInCamera(scenario, 0, t);
    ASSERT_EQ(bodies.size(), 1u);
    EXPECT_EQ(bodies[0].name, "Plate");
    ASSERT_EQ(bodies[0].tags.size(), 1u);
    // The sweep goes 40 mm along x in 1 s (half its period), the camera at the room origin.
    const Eigen::Vector3d expected(40 * std::min(t, 1.0), 0, 500);
    EXPECT_LT((bodies[0].body_to_camera.translation() - expected).norm(), 1e-6) << "t " << t;
  }
}

TEST_F(CameraScenario, TruthFramesSayWhatTheCameraSees) {
  const Scenario scenario = Parse(kOneCamera);
  TagRenderer renderer(scenario.cameras[0].intrinsics);
  for (const auto& [k, status] : {std::pair{3, PoseStatus::kOk}, {12, PoseStatus::kMissing}}) {
    const double t = CameraFrameTime(scenario.cameras[0], k);
    const RenderedFrame frame = renderer.Render(TagBodiesInCamera(scenario, 0, t),
                                                CameraRenderOptions(scenario, 0, t, k, 1));
    const SequenceFrame truth = CameraTruthFrame(scenario, 0, k, t, 1.7e9 + t, frame);
    EXPECT_DOUBLE_EQ(truth.timestamp_s, t);
    EXPECT_EQ(truth.frame_number, k);
    const SequenceTransform* plate = truth.FindTransform("PlateToCamA");
    ASSERT_NE(plate, nullptr);
    EXPECT_EQ(plate->status, status) << "frame " << k;  // frame 12 (1.2 s) is occluded
    const SequenceTransform* camera = truth.FindTransform("CamAToTracker");
    ASSERT_NE(camera, nullptr);
    EXPECT_EQ(camera->status, PoseStatus::kOk);
    ASSERT_EQ(truth.fields.size(), 1u);
    EXPECT_EQ(truth.fields[0].name, "ExposureUnixTime");
    EXPECT_NEAR(std::stod(truth.fields[0].value), 1.7e9 + t, 1e-6);
  }
  EXPECT_EQ(CameraFrameAtOrAfter(scenario.cameras[0], 0.3), 3);
  EXPECT_EQ(CameraFrameAtOrAfter(scenario.cameras[0], 0.31), 4);
}

TEST_F(CameraScenario, BadCamerasAndTagBodiesNameTheFieldAndReason) {
  std::string text = kOneCamera;
  auto with = [&](const std::string& from, const std::string& to) {
    std::string changed = text;
    const std::size_t at = changed.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return changed.replace(at, from.size(), to);
  };
  EXPECT_THAT(Problem(with(R"("tool": "Plate")", R"("tool": "Plat")")),
              HasSubstr("no tool named Plat"));
  EXPECT_THAT(Problem(with("plate-tags.json", "missing-tags.json")), HasSubstr("layout"));
  EXPECT_THAT(Problem(with(R"("rate_hz": 10,)", R"("rate_hz": 10, "distortion": [1, 2],)")),
              HasSubstr("expected 4, 5 or 8"));
  EXPECT_THAT(Problem(with(R"("fx": 600)", R"("fx": -1)")), HasSubstr("fx"));
  EXPECT_THAT(Problem(with(R"("rect_px": [0, 0, 639, 479])", R"("rect_px": [5, 0, 1, 479])")),
              HasSubstr("x0 < x1"));
  EXPECT_THAT(Problem(with(R"("name": "CamA")", R"("name": "Plate")")),
              HasSubstr("also a tool's name"));
  EXPECT_THAT(Problem(with(R"("period_s": 2}}
  ],)",
                           R"("period_s": 2}, "dropouts": [[1, 2]]}
  ],)")),
              HasSubstr("camera-only"));
  EXPECT_THAT(Problem(with(R"("igtl_port": 0,)", R"("igtl_port": 0, "zoom": 2,)")),
              HasSubstr("zoom"));
}

TEST(DemoRoomCameras, BothCamerasSeeEveryTagOfTheReferenceAndTheStylus) {
  const Scenario scenario =
      LoadScenario(fs::path(OSTNAV_SOURCE_DIR) / "configs/sim/demo-room-cameras.json");
  ASSERT_EQ(scenario.cameras.size(), 2u);
  ASSERT_EQ(scenario.tools.size(), 2u);
  // The layouts place the tags in the tools' own frames, so the server's <Body>ToCamA (of the
  // same layout files) is the truth's <Tool>ToCamA and meets the NDI's <Tool>ToTracker.
  for (const ScenarioTagBody& body : scenario.tag_bodies) {
    EXPECT_EQ(body.layout.body, body.tool);
    EXPECT_TRUE(body.tags_to_tool.isApprox(Rigid3::Identity()));
  }
  for (std::size_t c = 0; c < 2; ++c) {
    TagRenderer renderer(scenario.cameras[c].intrinsics);
    for (double t : {0.0, 3.7}) {
      RenderOptions options = CameraRenderOptions(scenario, c, t, 0, 1);
      const RenderedFrame frame = renderer.Render(TagBodiesInCamera(scenario, c, t), options);
      ASSERT_EQ(frame.tags.size(), 6u);
      for (const TagTruth& tag : frame.tags) {
        EXPECT_TRUE(tag.in_view) << scenario.cameras[c].name << " tag " << tag.id;
        // Seen at a useful size and not edge-on: 40-60 px tags, tilted 15-45 degrees.
        const double edge_px = (tag.corners_px[0] - tag.corners_px[1]).norm();
        EXPECT_GT(edge_px, 30) << tag.id;
        const Eigen::Vector3d normal = tag.tag_to_camera.linear().col(2);
        const double tilt_deg =
            std::acos(normal.dot(tag.tag_to_camera.translation().normalized())) * 180 / kPi;
        EXPECT_GT(tilt_deg, 10) << tag.id;
        EXPECT_LT(tilt_deg, 50) << tag.id;
      }
    }
  }
}

}  // namespace
}  // namespace ostnav::sim
