// ostnav-calibrate camera, rig and hand-eye run as real programs on files written here with known
// truth: rendered board and tag images (sim/camera), intrinsics and layout files, a recording of
// simulated tracker and camera poses. Checks numbers, the files written (and that the previous
// version is kept), the rejected image named, and exit codes 0 / 2 / 1.
#include "calibration/calibration_board.h"
#include "core/rigid_transform.h"
#include "core/sequence_file.h"
#include "core/transform_repository.h"
#include "sim/camera/board_renderer.h"
#include "sim/camera/tag_renderer.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

namespace ostnav {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

const std::string kBin = std::string(OSTNAV_BINARY_DIR) + "/bin/";

struct Outcome {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::string Slurp(const fs::path& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

void WritePng(const fs::path& path, const sim::GrayImage& image) {
  const cv::Mat mat(image.height, image.width, CV_8UC1,
                    const_cast<std::uint8_t*>(image.pixels.data()));
  ASSERT_TRUE(cv::imwrite(path.string(), mat)) << path;
}

class CalibrateCameraCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("ostnav_camcli_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path Path(const std::string& name) const { return dir_ / name; }

  Outcome Calibrate(const std::string& arguments) const {
    const std::string out = Path("stdout.txt"), err = Path("stderr.txt");
    const std::string command =
        kBin + "ostnav-calibrate " + arguments + " > '" + out + "' 2> '" + err + "' < /dev/null";
    const int status = std::system(command.c_str());
    Outcome o;
    o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    o.out = Slurp(out);
    o.err = Slurp(err);
    return o;
  }

  fs::path dir_;
};

sim::SimCamera VgaCamera() {
  sim::SimCamera camera;
  camera.fx = 610;
  camera.fy = 604;
  camera.cx = 324.3;
  camera.cy = 236.8;
  camera.distortion = {-0.12, 0.08, 0, 0, 0};
  return camera;
}

// `count` chessboard views, tilted up to 40 degrees, into `folder` as view00.png, ...
void RenderChessboards(const fs::path& folder, int count, unsigned seed) {
  fs::create_directories(folder);
  const calibration::BoardSpec board = calibration::ParseBoardSpec("chessboard:9x6:22");
  const sim::BoardRenderer renderer(VgaCamera(), board);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1, 1);
  const Eigen::Vector3d centre(88, 55, 0);
  for (int i = 0; i < count; ++i) {
    const double depth = 425 + 90 * unit(rng);
    const Eigen::Vector3d where(60 * unit(rng), 45 * unit(rng), depth);
    const Eigen::Matrix3d tilt =
        (Eigen::AngleAxisd(RadiansFromDegrees(40 * unit(rng)), Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(RadiansFromDegrees(40 * unit(rng)), Eigen::Vector3d::UnitY()))
            .toRotationMatrix();
    Rigid3 pose = Rigid3::Identity();
    pose.linear() = tilt;
    pose.translation() = where - tilt * centre;
    sim::RenderOptions options;
    options.seed = seed + i;
    char name[32];
    std::snprintf(name, sizeof name, "view%02d.png", i);
    WritePng(folder / name, renderer.Render(pose, options).image);
  }
}

TEST_F(CalibrateCameraCli, CameraRecoversTheIntrinsicsAndNamesTheRejectedImage) {
  RenderChessboards(Path("images"), 12, 5);
  sim::GrayImage blank;
  blank.width = 640;
  blank.height = 480;
  blank.pixels.assign(640 * 480, 120);
  WritePng(Path("images") / "blank.png", blank);

  const std::string command = "camera --images " + Path("images").string() +
                              " --board chessboard:9x6:22 --out " + Path("camA.json").string();
  const Outcome o = Calibrate(command + " --json");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const Json j = Json::parse(o.out);
  EXPECT_NEAR(j["fx"].get<double>(), 610, 0.005 * 610);
  EXPECT_NEAR(j["fy"].get<double>(), 604, 0.005 * 604);
  EXPECT_NEAR(j["cx"].get<double>(), 324.3, 2.0);
  EXPECT_NEAR(j["cy"].get<double>(), 236.8, 2.0);
  EXPECT_LT(j["rms_px"].get<double>(), 0.3);
  ASSERT_EQ(j["rejected"].size(), 1u);
  EXPECT_EQ(j["rejected"][0]["image"], "blank.png");
  EXPECT_NE(o.err.find("rejected blank.png"), std::string::npos) << o.err;
  EXPECT_EQ(j["per_image_px"].size(), 12u);

  // The file has exactly the keys the server's loader reads.
  const Json file = Json::parse(Slurp(Path("camA.json")));
  std::vector<std::string> keys;
  for (const auto& [key, value] : file.items()) keys.push_back(key);
  EXPECT_EQ(keys,
            (std::vector<std::string>{"cx", "cy", "distortion", "fx", "fy", "height",
                                      "per_image_px", "principal_point_sd_px", "rms_px", "width"}));
  EXPECT_GT(file["principal_point_sd_px"][0].get<double>(), 0.0);
  EXPECT_EQ(file["width"], 640);
  EXPECT_EQ(file["distortion"].size(), 5u);

  // Again: the first version is kept.
  const Outcome again = Calibrate(command);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_TRUE(fs::exists(Path("camA.json.1")));
  EXPECT_NE(again.out.find("fx, fy (px)"), std::string::npos) << again.out;
}

TEST_F(CalibrateCameraCli, CameraRefusesTooFewViewsAndRejectsABadCommandLine) {
  RenderChessboards(Path("few"), 3, 6);
  const Outcome few = Calibrate("camera --images " + Path("few").string() +
                                " --board chessboard:9x6:22 --out " + Path("c.json").string());
  EXPECT_EQ(few.exit_code, 2) << few.err;
  EXPECT_NE(few.err.find("3 views"), std::string::npos) << few.err;
  EXPECT_FALSE(fs::exists(Path("c.json")));

  const Outcome bad = Calibrate("camera --images " + Path("few").string() +
                                " --board chessboard:9x6 --out " + Path("c.json").string());
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("chessboard:COLSxROWS:SQUARE_MM"), std::string::npos) << bad.err;
  const Outcome missing = Calibrate("camera --images " + Path("nowhere").string() +
                                    " --board chessboard:9x6:22 --out " + Path("c.json").string());
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("is not a folder"), std::string::npos) << missing.err;
}

TEST_F(CalibrateCameraCli, RigRecoversCameraBToCameraAFromRenderedTags) {
  // Two 1280x720 cameras 250 mm apart, turned 10 degrees towards each other.
  sim::SimCamera camera;
  camera.width = 1280;
  camera.height = 720;
  camera.fx = camera.fy = 950;
  camera.cx = 639.5;
  camera.cy = 359.5;
  camera.distortion = {-0.02, 0.01, 0, 0, 0};
  const Rigid3 b_to_a = FromRotationVector(Eigen::Vector3d(0, RadiansFromDegrees(-10), 0),
                                           Eigen::Vector3d(250, 0, 20));
  for (const char* name : {"a.json", "b.json"}) {
    std::ofstream(Path(name)) << "{\"fx\": 950, \"fy\": 950, \"cx\": 639.5, \"cy\": 359.5, "
                                 "\"distortion\": [-0.02, 0.01, 0, 0, 0], \"width\": 1280, "
                                 "\"height\": 720}\n";
  }
  std::ofstream(Path("layout.json")) << R"({"body": "Reference", "tags": [
        {"id": 0, "size_mm": 40, "translation_mm": [-30, -30, 0]},
        {"id": 1, "size_mm": 40, "translation_mm": [30, -30, 0]},
        {"id": 2, "size_mm": 40, "translation_mm": [-30, 30, 0], "rotation_deg": [0, -25, 0]},
        {"id": 3, "size_mm": 40, "translation_mm": [30, 30, 0], "rotation_deg": [0, 25, 0]}]})";
  sim::SimTagBody body;
  body.name = "Reference";
  const std::vector<std::tuple<int, Eigen::Vector3d, Eigen::Vector3d>> tags = {
      {0, {-30, -30, 0}, {0, 0, 0}},
      {1, {30, -30, 0}, {0, 0, 0}},
      {2, {-30, 30, 0}, {0, -25, 0}},
      {3, {30, 30, 0}, {0, 25, 0}}};
  for (const auto& [id, t, r] : tags) {
    sim::SimTag tag;
    tag.id = id;
    tag.size_mm = 40;
    tag.tag_to_body = FromRotationVector(RadiansFromDegrees(1.0) * r, t);
    body.tags.push_back(tag);
  }
  fs::create_directories(Path("A"));
  fs::create_directories(Path("B"));
  sim::TagRenderer renderer(camera);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> unit(-1, 1);
  for (int f = 0; f < 10; ++f) {
    const Rigid3 body_to_a = FromRotationVector(
        RadiansFromDegrees(20) * Eigen::Vector3d(unit(rng), unit(rng), unit(rng)),
        Eigen::Vector3d(125 + 60 * unit(rng), 40 * unit(rng), 600 + 80 * unit(rng)));
    char name[32];
    std::snprintf(name, sizeof name, "frame%02d.png", f);
    sim::RenderOptions options;
    options.seed = 100 + f;
    body.body_to_camera = body_to_a;
    WritePng(Path("A") / name, renderer.Render({body}, options).image);
    body.body_to_camera = b_to_a.inverse() * body_to_a;
    WritePng(Path("B") / name, renderer.Render({body}, options).image);
  }
  const Outcome o =
      Calibrate("rig --images " + Path("A").string() + "," + Path("B").string() + " --intrinsics " +
                Path("a.json").string() + "," + Path("b.json").string() + " --layout " +
                Path("layout.json").string() + " --out " + Path("rig.json").string() + " --json");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  TransformRepository repository;
  repository.LoadStatic(Path("rig.json"));
  const TransformResult r = repository.Get("CamB", "CamA", 0);
  ASSERT_TRUE(r.ok()) << r.reason;
  const double mm = (r.pose.transform.translation() - b_to_a.translation()).norm();
  const double deg =
      DegreesFromRadians(RotationAngleBetween(r.pose.transform.linear(), b_to_a.linear()));
  std::cout << "rig from rendered tags: CameraBToCameraA error " << mm << " mm " << deg << " deg\n";
  EXPECT_LT(mm, 1.0);
  EXPECT_LT(deg, 0.2);
  const Json j = Json::parse(o.out);
  EXPECT_LT(j["rms_px"].get<double>(), 0.5);
}

// A body turned about every axis in front of a tracker and a camera, with Vicra-like and
// camera-like noise, as a PLUS recording.
void WriteHandEyeRecording(const fs::path& path, const Rigid3& tags_to_markers,
                           const Rigid3& camera_to_tracker, bool one_axis) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::normal_distribution<double> n(0, 1);
  // A random rotation about the pose's own origin and a random shift along the axes of the frame
  // it maps into (the camera's depth along z).
  const auto jitter = [&](const Rigid3& pose, double deg, double lateral_mm, double depth_mm) {
    Rigid3 noisy = pose;
    noisy.linear() =
        FromRotationVector(RadiansFromDegrees(deg) * Eigen::Vector3d(n(rng), n(rng), n(rng)))
            .linear() *
        pose.linear();
    noisy.translation() +=
        Eigen::Vector3d(lateral_mm * n(rng), lateral_mm * n(rng), depth_mm * n(rng));
    return noisy;
  };
  Sequence sequence;
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d turn =
        one_axis ? Eigen::Vector3d(0, 0, RadiansFromDegrees(35 * unit(rng)))
                 : RadiansFromDegrees(35) * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    const Rigid3 markers_to_tracker = FromRotationVector(
        turn, Eigen::Vector3d(100 * unit(rng), 100 * unit(rng), -1200 + 100 * unit(rng)));
    const Rigid3 tags_to_camera =
        jitter(camera_to_tracker.inverse() * markers_to_tracker * tags_to_markers, 0.3, 0.3, 1.5);
    SequenceFrame frame;
    frame.timestamp_s = 0.1 * i;
    SequenceTransform tracker{"ReferenceToTracker",
                              jitter(markers_to_tracker, 0.1, 0.25, 0.25).matrix(),
                              PoseStatus::kOk};
    SequenceTransform tags{"ReferenceTagsToCamA", tags_to_camera.matrix(),
                           i == 7 ? PoseStatus::kMissing : PoseStatus::kOk};
    frame.transforms = {tracker, tags};
    sequence.frames.push_back(frame);
  }
  sequence.pixels.width = 0;
  sequence.pixels.height = 0;
  WriteSequenceFile(path, sequence);
}

TEST_F(CalibrateCameraCli, HandEyeWritesCamAToTrackerAsAStaticTransform) {
  const Rigid3 tags_to_markers =
      FromRotationVector(Eigen::Vector3d(0.1, -0.2, 1.5), Eigen::Vector3d(30, -15, 40));
  const Rigid3 camera_to_tracker =
      FromRotationVector(Eigen::Vector3d(0.3, 2.6, -0.2), Eigen::Vector3d(450, -120, -1350));
  WriteHandEyeRecording(Path("he.igs.mha"), tags_to_markers, camera_to_tracker, false);
  const std::string command = "hand-eye --recording " + Path("he.igs.mha").string() +
                              " --tracker ReferenceToTracker --camera ReferenceTagsToCamA --out " +
                              Path("CamAToTracker.json").string();
  const Outcome o = Calibrate(command + " --json");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const Json j = Json::parse(o.out);
  EXPECT_EQ(j["poses"], 49);  // frame 7's camera pose is MISSING
  TransformRepository repository;
  repository.LoadStatic(Path("CamAToTracker.json"));
  const TransformResult y = repository.Get("CamA", "Tracker", 0);
  const TransformResult x = repository.Get("ReferenceTags", "Reference", 0);
  ASSERT_TRUE(y.ok()) << y.reason;
  ASSERT_TRUE(x.ok()) << x.reason;
  EXPECT_LT((y.pose.transform.translation() - camera_to_tracker.translation()).norm(), 1.5);
  EXPECT_LT(DegreesFromRadians(
                RotationAngleBetween(y.pose.transform.linear(), camera_to_tracker.linear())),
            0.2);  // 49 poses of 0.32 degrees per axis: about 0.08 degrees typical
  EXPECT_LT((x.pose.transform.translation() - tags_to_markers.translation()).norm(), 1.0);
  const Outcome again = Calibrate(command);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_TRUE(fs::exists(Path("CamAToTracker.json.1")));
}

TEST_F(CalibrateCameraCli, HandEyeRefusesOneAxisMotion) {
  WriteHandEyeRecording(Path("axis.igs.mha"), Rigid3::Identity(),
                        FromRotationVector(Eigen::Vector3d(0, 3, 0), Eigen::Vector3d(0, 0, -1300)),
                        true);
  const Outcome o = Calibrate("hand-eye --recording " + Path("axis.igs.mha").string() +
                              " --tracker ReferenceToTracker --camera ReferenceTagsToCamA --out " +
                              Path("out.json").string());
  EXPECT_EQ(o.exit_code, 2) << o.err;
  EXPECT_NE(o.err.find("one axis"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(Path("out.json")));
}

}  // namespace
}  // namespace ostnav
