// The camera part of the device-set config: a full camera entry loads with its values and
// defaults, the example configs/demo-cameras.json loads, and each kind of mistake is refused with
// the file, the field path and the reason.
#include "core/device_set_config.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "core/config_reader.h"
#include "core/logging.h"

namespace ostnav {
namespace {

namespace fs = std::filesystem;

constexpr const char* kReferenceTags = R"({"body": "Reference", "tags": [
    {"id": 0, "size_mm": 40, "translation_mm": [-35, -35, 0]},
    {"id": 1, "size_mm": 40, "translation_mm": [35, -35, 0]}]})";
constexpr const char* kPointerTags = R"({"body": "Pointer", "tags": [
    {"id": 7, "size_mm": 24}]})";

// Each test gets a folder with an intrinsics placeholder, two tag layouts, a video placeholder
// and a frames folder; the config is written there as cameras.json.
class CameraConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SetLogLevel(LogLevel::kError);  // the warnings are checked in the struct
    static std::atomic<int> counter{0};
    folder_ = fs::temp_directory_path() / ("ostnav_camera_config_test_" + std::to_string(getpid()) +
                                           "_" + std::to_string(counter++));
    fs::create_directories(folder_ / "tags");
    fs::create_directories(folder_ / "frames");
    Write("CamA-intrinsics.json", "{}");
    Write("tags/reference.json", kReferenceTags);
    Write("tags/pointer.json", kPointerTags);
    Write("clip.avi", "x");
    file_ = folder_ / "cameras.json";
  }
  void TearDown() override {
    fs::remove_all(folder_);
    SetLogLevel(LogLevel::kInfo);
  }

  void Write(const std::string& name, const std::string& text) {
    std::ofstream(folder_ / name, std::ios::binary) << text;
  }

  DeviceSetConfig Load(const std::string& text) {
    Write("cameras.json", text);
    return LoadDeviceSetConfig(file_);
  }

  ConfigError Refused(const std::string& text) {
    try {
      Load(text);
    } catch (const ConfigError& e) {
      return e;
    }
    ADD_FAILURE() << "the config was accepted:\n" << text;
    return ConfigError("", "", "");
  }

  // A camera device named CamA whose "camera" object holds `members` (JSON, no braces).
  static std::string Camera(const std::string& members, const std::string& rest = "") {
    return R"({"devices": [{"name": "CamA", "type": "camera", "camera": {)" + members + "}}]" +
           rest + "}";
  }
  static std::string Minimal(const std::string& source, const std::string& extra = "") {
    return Camera(R"("intrinsics": "CamA-intrinsics.json", "camera_frame": "CamA",
                     "bodies": ["tags/reference.json"], "source": )" +
                  source + extra);
  }

  fs::path folder_;
  fs::path file_;
};

TEST_F(CameraConfigTest, AFullCameraEntryLoadsWithItsValues) {
  const DeviceSetConfig config = Load(Camera(R"(
      "intrinsics": "CamA-intrinsics.json", "camera_frame": "CamA",
      "bodies": ["tags/reference.json", "tags/pointer.json"],
      "source": {"type": "v4l2", "device": "/dev/video2", "width": 1280, "height": 720, "fps": 30},
      "frame_rate_hz": 15,
      "detector": {"family": "tag36h11", "decimate": 3, "sigma": 0.8, "refine_edges": false},
      "pixel_noise_px": 0.3,
      "roi": {"enabled": false, "full_frame_every": 5, "margin_px": 20})",
                                             R"(, "publish": ["ReferenceToCamA"])"));
  ASSERT_EQ(config.devices.size(), 1u);
  const DeviceConfig& device = config.devices[0];
  EXPECT_EQ(device.type, DeviceType::kCamera);
  EXPECT_STREQ(ToString(device.type), "camera");
  ASSERT_TRUE(device.camera.has_value());
  const CameraDeviceConfig& camera = *device.camera;
  EXPECT_EQ(camera.intrinsics, folder_ / "CamA-intrinsics.json");
  EXPECT_EQ(camera.camera_frame, "CamA");
  ASSERT_EQ(camera.layouts.size(), 2u);
  EXPECT_EQ(camera.layouts[0].body, "Reference");
  EXPECT_EQ(camera.layouts[1].body, "Pointer");
  EXPECT_EQ(camera.bodies[1], folder_ / "tags/pointer.json");
  EXPECT_EQ(camera.source.type, CameraSourceType::kV4l2);
  ASSERT_TRUE(camera.source.v4l2.has_value());
  EXPECT_FALSE(camera.source.video || camera.source.folder || camera.source.igtl);
  EXPECT_EQ(camera.source.v4l2->device, "/dev/video2");
  EXPECT_EQ(camera.source.v4l2->width, 1280);
  EXPECT_EQ(camera.source.v4l2->height, 720);
  EXPECT_DOUBLE_EQ(camera.source.v4l2->fps, 30);
  EXPECT_DOUBLE_EQ(camera.frame_rate_hz, 15);
  EXPECT_DOUBLE_EQ(camera.detector.decimate, 3);
  EXPECT_DOUBLE_EQ(camera.detector.sigma, 0.8);
  EXPECT_FALSE(camera.detector.refine_edges);
  EXPECT_DOUBLE_EQ(camera.pixel_noise_px, 0.3);
  EXPECT_FALSE(camera.roi.enabled);
  EXPECT_EQ(camera.roi.full_frame_every, 5);
  EXPECT_EQ(camera.roi.margin_px, 20);
  EXPECT_TRUE(config.warnings.empty());
}

TEST_F(CameraConfigTest, DefaultsAndEachSourceType) {
  const CameraDeviceConfig v4l2 = *Load(Minimal(R"({"type": "v4l2"})")).devices[0].camera;
  EXPECT_EQ(v4l2.source.v4l2->device, "/dev/video0");
  EXPECT_EQ(v4l2.source.v4l2->width, 0);
  EXPECT_DOUBLE_EQ(v4l2.frame_rate_hz, 30);
  EXPECT_EQ(v4l2.detector.family, "tag36h11");
  EXPECT_DOUBLE_EQ(v4l2.detector.decimate, 2);
  EXPECT_TRUE(v4l2.detector.refine_edges);
  EXPECT_DOUBLE_EQ(v4l2.pixel_noise_px, 0.25);
  EXPECT_TRUE(v4l2.roi.enabled);
  EXPECT_EQ(v4l2.roi.full_frame_every, 10);
  EXPECT_EQ(v4l2.roi.margin_px, 40);

  const CameraDeviceConfig video =
      *Load(Minimal(R"({"type": "video", "file": "clip.avi", "loop": true})")).devices[0].camera;
  EXPECT_EQ(video.source.type, CameraSourceType::kVideo);
  EXPECT_EQ(video.source.video->file, folder_ / "clip.avi");
  EXPECT_TRUE(video.source.video->loop);

  // The folder's rate is the camera's nominal rate unless frame_rate_hz says otherwise.
  const CameraDeviceConfig folder =
      *Load(Minimal(R"({"type": "folder", "folder": "frames", "rate_hz": 12})")).devices[0].camera;
  EXPECT_EQ(folder.source.type, CameraSourceType::kFolder);
  EXPECT_EQ(folder.source.folder->folder, folder_ / "frames");
  EXPECT_DOUBLE_EQ(folder.source.folder->rate_hz, 12);
  EXPECT_FALSE(folder.source.folder->loop);
  EXPECT_DOUBLE_EQ(folder.frame_rate_hz, 12);

  const CameraDeviceConfig igtl =
      *Load(Minimal(R"({"type": "igtl", "port": 18951})")).devices[0].camera;
  EXPECT_EQ(igtl.source.type, CameraSourceType::kIgtl);
  EXPECT_EQ(igtl.source.igtl->host, "127.0.0.1");
  EXPECT_EQ(igtl.source.igtl->port, 18951);
  EXPECT_EQ(igtl.source.igtl->device_name, "CamA");  // the device's name
}

TEST_F(CameraConfigTest, TheValidityWindowIsTheDevicesUnlessGiven) {
  EXPECT_FALSE(Load(Minimal(R"({"type": "v4l2"})")).devices[0].camera->validity_s.has_value());
  const CameraDeviceConfig slow =
      *Load(Minimal(R"({"type": "v4l2"})", R"(, "validity_s": 0.3)")).devices[0].camera;
  ASSERT_TRUE(slow.validity_s.has_value());
  EXPECT_DOUBLE_EQ(*slow.validity_s, 0.3);
  const ConfigError error = Refused(Minimal(R"({"type": "v4l2"})", R"(, "validity_s": 0)"));
  EXPECT_EQ(error.field_path(), "devices[0].camera.validity_s");
}

TEST_F(CameraConfigTest, TheCoarseFullFrameSearchIsOffUnlessGiven) {
  EXPECT_DOUBLE_EQ(Load(Minimal(R"({"type": "v4l2"})")).devices[0].camera->roi.search_decimation,
                   0);
  const CameraDeviceConfig coarse =
      *Load(Minimal(R"({"type": "v4l2"})", R"(, "roi": {"search_decimation": 4})"))
           .devices[0]
           .camera;
  EXPECT_DOUBLE_EQ(coarse.roi.search_decimation, 4);
  const ConfigError error =
      Refused(Minimal(R"({"type": "v4l2"})", R"(, "roi": {"search_decimation": 9})"));
  EXPECT_EQ(error.field_path(), "devices[0].camera.roi.search_decimation");
}

TEST_F(CameraConfigTest, AFrameRateAboveTheSourcesIsAWarning) {
  const DeviceSetConfig config = Load(Minimal(
      R"({"type": "folder", "folder": "frames", "rate_hz": 5})", R"(, "frame_rate_hz": 30)"));
  ASSERT_EQ(config.warnings.size(), 1u);
  EXPECT_NE(config.warnings[0].find("MISSING between frames"), std::string::npos)
      << config.warnings[0];
}

TEST_F(CameraConfigTest, TheExampleCameraSetLoads) {
  SetLogLevel(LogLevel::kOff);
  const DeviceSetConfig config =
      LoadDeviceSetConfig(fs::path(OSTNAV_SOURCE_DIR) / "configs" / "demo-cameras.json");
  ASSERT_FALSE(config.devices.empty());
  const DeviceConfig* camera = config.FindDevice("CamA");
  ASSERT_NE(camera, nullptr);
  ASSERT_TRUE(camera->camera.has_value());
  EXPECT_EQ(camera->camera->camera_frame, "CamA");
  EXPECT_GE(camera->camera->layouts.size(), 1u);
}

struct Mistake {
  std::string what;
  std::string config;  // the camera object's members, or a whole file when it starts with '{'
  std::string field;
  std::string reason_part;
};

TEST_F(CameraConfigTest, MistakesNameTheFileTheFieldAndTheReason) {
  const std::string base = R"("intrinsics": "CamA-intrinsics.json", "camera_frame": "CamA", )";
  const std::string bodies = R"("bodies": ["tags/reference.json"], )";
  const std::string v4l2 = R"("source": {"type": "v4l2"})";
  const std::vector<Mistake> mistakes = {
      {"no intrinsics", R"("camera_frame": "CamA", )" + bodies + v4l2,
       "devices[0].camera.intrinsics", "required field is missing"},
      {"intrinsics file missing",
       R"("intrinsics": "nope.json", "camera_frame": "CamA", )" + bodies + v4l2,
       "devices[0].camera.intrinsics", "does not exist"},
      {"camera frame not a frame name",
       R"("intrinsics": "CamA-intrinsics.json", "camera_frame": "cam a", )" + bodies + v4l2,
       "devices[0].camera.camera_frame", "not a usable frame name"},
      {"no bodies", base + R"("bodies": [], )" + v4l2, "devices[0].camera.bodies",
       "at least one body"},
      {"body file missing", base + R"("bodies": ["tags/none.json"], )" + v4l2,
       "devices[0].camera.bodies[0]", "does not exist"},
      {"body twice", base + R"("bodies": ["tags/reference.json", "tags/reference.json"], )" + v4l2,
       "devices[0].camera.bodies[1]", "already given by devices[0].camera.bodies[0]"},
      {"family mismatch", base + bodies + v4l2 + R"(, "detector": {"family": "tag25h9"})",
       "devices[0].camera.bodies[0]", "the detector looks for tag25h9"},
      {"unknown source type", base + bodies + R"("source": {"type": "webcam"})",
       "devices[0].camera.source.type", "webcam"},
      {"no source", base + bodies + R"("frame_rate_hz": 30)", "devices[0].camera.source",
       "required field is missing"},
      {"key of another source type",
       base + bodies + R"("source": {"type": "v4l2", "file": "x.avi"})",
       "devices[0].camera.source.file", "unknown key"},
      {"v4l2 device not a path",
       base + bodies + R"("source": {"type": "v4l2", "device": "video0"})",
       "devices[0].camera.source.device", "expected a path like /dev/video0"},
      {"width without height", base + bodies + R"("source": {"type": "v4l2", "width": 640})",
       "devices[0].camera.source", "both \"width\" and \"height\""},
      {"video file missing", base + bodies + R"("source": {"type": "video", "file": "gone.avi"})",
       "devices[0].camera.source.file", "does not exist"},
      {"folder is a file", base + bodies + R"("source": {"type": "folder", "folder": "clip.avi"})",
       "devices[0].camera.source.folder", "is not a folder"},
      {"folder rate zero",
       base + bodies + R"("source": {"type": "folder", "folder": "frames", "rate_hz": 0})",
       "devices[0].camera.source.rate_hz", "out of range"},
      {"igtl port", base + bodies + R"("source": {"type": "igtl", "port": 0})",
       "devices[0].camera.source.port", "out of range"},
      {"igtl name too long",
       base + bodies + R"("source": {"type": "igtl", "device_name": "ACameraNameThatIsTooLong"})",
       "devices[0].camera.source.device_name", "20 bytes"},
      {"decimation", base + bodies + v4l2 + R"(, "detector": {"decimate": 0.5})",
       "devices[0].camera.detector.decimate", "out of range"},
      {"detector typo", base + bodies + v4l2 + R"(, "detector": {"refine_edge": true})",
       "devices[0].camera.detector.refine_edge", "did you mean 'refine_edges'?"},
      {"full frame every 0", base + bodies + v4l2 + R"(, "roi": {"full_frame_every": 0})",
       "devices[0].camera.roi.full_frame_every", "out of range"},
      {"pixel noise", base + bodies + v4l2 + R"(, "pixel_noise_px": -1)",
       "devices[0].camera.pixel_noise_px", "out of range"},
      {"unknown camera key", base + bodies + v4l2 + R"(, "tools": [])", "devices[0].camera.tools",
       "unknown key"},
  };
  for (const Mistake& m : mistakes) {
    const ConfigError error = Refused(Camera(m.config));
    EXPECT_EQ(error.file(), file_.string()) << m.what;
    EXPECT_EQ(error.field_path(), m.field) << m.what << ": " << error.what();
    EXPECT_NE(error.reason().find(m.reason_part), std::string::npos)
        << m.what << ": " << error.what();
  }
}

TEST_F(CameraConfigTest, TagIdsMustTellTheBodiesApart) {
  Write("tags/clash.json", R"({"body": "Clash", "tags": [{"id": 1, "size_mm": 30}]})");
  const ConfigError error = Refused(Camera(R"("intrinsics": "CamA-intrinsics.json",
      "camera_frame": "CamA", "bodies": ["tags/reference.json", "tags/clash.json"],
      "source": {"type": "v4l2"})"));
  EXPECT_EQ(error.field_path(), "devices[0].camera.bodies[1]");
  EXPECT_NE(error.reason().find("tag 1 is also on the body \"Reference\""), std::string::npos)
      << error.what();
}

TEST_F(CameraConfigTest, ABadLayoutFileIsNamedWithItsOwnField) {
  Write("tags/bad.json", R"({"body": "Bad", "tags": [{"id": 1}]})");
  try {
    Load(Camera(R"("intrinsics": "CamA-intrinsics.json", "camera_frame": "CamA",
                   "bodies": ["tags/bad.json"], "source": {"type": "v4l2"})"));
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), (folder_ / "tags/bad.json").string());
    EXPECT_EQ(e.field_path(), "tags[0].size_mm");
  }
}

TEST_F(CameraConfigTest, TwoCamerasNeedTwoFramesAndToolsCannotNameACamera) {
  const std::string camera = R"({"name": "CamA", "type": "camera", "camera": {
      "intrinsics": "CamA-intrinsics.json", "camera_frame": "CamA",
      "bodies": ["tags/reference.json"], "source": {"type": "v4l2"}}})";
  std::string second = camera;
  second.replace(second.find("\"CamA\""), 6, "\"CamB\"");
  const ConfigError same_frame = Refused(R"({"devices": [)" + camera + ", " + second + "]}");
  EXPECT_EQ(same_frame.field_path(), "devices[1].camera.camera_frame");
  EXPECT_NE(same_frame.reason().find("already the camera \"CamA\"'s"), std::string::npos)
      << same_frame.what();

  Write("tool.json", "{}");
  const ConfigError tool = Refused(R"({"devices": [)" + camera +
                                   R"(], "tools": [{"name": "Pointer", "device": "CamA",
                                                    "geometry": "tool.json"}]})");
  EXPECT_EQ(tool.field_path(), "tools[0].device");
  EXPECT_NE(tool.reason().find("is a camera"), std::string::npos) << tool.what();
}

}  // namespace
}  // namespace ostnav
