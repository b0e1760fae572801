// ostnav-preop as a real process: the documented exit codes (0 ok, 2 refused input with the
// reason on stderr, 1 other errors) on good and bad inputs, and its --json outputs.
#include "preop/surgical_plan.h"
#include "preop/volume_file.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace ostnav::preop {
namespace {

namespace fs = std::filesystem;

struct ProcessResult {
  int code = -1;
  std::string out;
  std::string err;
};

class PreopCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    folder_ = fs::temp_directory_path() /
              ("ostnav_preop_cli_" +
               std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(folder_);
    fs::create_directories(folder_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(folder_);
  }

  ProcessResult Preop(const std::string& arguments) {
    const fs::path out = folder_ / "stdout.txt", err = folder_ / "stderr.txt";
    const std::string command = std::string(OSTNAV_BINARY_DIR) + "/bin/ostnav-preop " + arguments +
                                " > " + out.string() + " 2> " + err.string();
    const int status = std::system(command.c_str());
    ProcessResult run;
    run.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::ostringstream o, e;
    o << std::ifstream(out).rdbuf();
    e << std::ifstream(err).rdbuf();
    run.out = o.str();
    run.err = e.str();
    return run;
  }

  // A small CT: a 20 mm bright cube in water.
  fs::path SmallCt() {
    CtVolume ct;
    ct.geometry.size = {40, 40, 30};
    ct.geometry.spacing_mm = {1, 1, 1.5};
    ct.hu.assign(ct.geometry.VoxelCount(), 0.f);
    for (int k = 8; k < 22; ++k) {
      for (int j = 10; j < 30; ++j) {
        for (int i = 10; i < 30; ++i) ct.hu[ct.geometry.Offset(i, j, k)] = 1000.f;
      }
    }
    const fs::path path = folder_ / "ct.mha";
    WriteCtVolume(ct, path);
    return path;
  }

  fs::path folder_;
};

TEST_F(PreopCliTest, SegmentThenSurfaceGivesTheCube) {
  const fs::path ct = SmallCt();
  const ProcessResult segment =
      Preop("segment --ct " + ct.string() + " --threshold 500 --seed 20,20,20 --out " +
            (folder_ / "label.mha").string() + " --json");
  ASSERT_EQ(segment.code, 0) << segment.err;
  EXPECT_EQ(nlohmann::json::parse(segment.out)["voxels"], 20 * 20 * 14);
  const ProcessResult surface =
      Preop("surface --labels " + (folder_ / "label.mha").string() + " --smooth 0 --out " +
            (folder_ / "cube.stl").string() + " --json");
  ASSERT_EQ(surface.code, 0) << surface.err;
  const nlohmann::json measures = nlohmann::json::parse(surface.out);
  EXPECT_TRUE(measures["closed"].get<bool>());
  // The iso-surface at 0.5 of a binary cube cuts each corner: within 3 % of 20 x 20 x 21 mm.
  EXPECT_NEAR(measures["volume_mm3"].get<double>(), 20 * 20 * 21, 0.03 * 20 * 20 * 21);
  EXPECT_TRUE(fs::exists(folder_ / "cube.stl"));
}

TEST_F(PreopCliTest, BadInputsGetTheDocumentedExitCodes) {
  const fs::path ct = SmallCt();
  fs::create_directories(folder_ / "empty");
  ProcessResult run = Preop("info --ct " + (folder_ / "empty").string());
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("holds no files"), std::string::npos) << run.err;

  const std::uintmax_t size = fs::file_size(ct);
  fs::copy_file(ct, folder_ / "cut.mha");
  fs::resize_file(folder_ / "cut.mha", size / 2);
  run = Preop("segment --ct " + (folder_ / "cut.mha").string() + " --threshold 500 --out " +
              (folder_ / "x.mha").string());
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("truncated"), std::string::npos) << run.err;

  std::ofstream(folder_ / "notes.mha") << "hello\n";
  run = Preop("fiducials --ct " + (folder_ / "notes.mha").string());
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("not a MetaImage"), std::string::npos) << run.err;

  run = Preop("segment --ct " + ct.string() + " --threshold 3000 --out " +
              (folder_ / "x.mha").string());
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("selects no voxel"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(folder_ / "x.mha"));

  run = Preop("fiducials --ct " + ct.string() + " --json");  // no markers in the cube
  EXPECT_EQ(run.code, 2);
  EXPECT_FALSE(nlohmann::json::parse(run.out)["ok"].get<bool>());
  EXPECT_NE(run.err.find("too few fiducials"), std::string::npos) << run.err;

  run = Preop("segment --ct " + ct.string() + " --threshold abc --out x.mha");
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.err.find("usage"), std::string::npos);
  EXPECT_EQ(Preop("frobnicate").code, 1);
  EXPECT_EQ(Preop("segment --help").code, 0);
}

TEST_F(PreopCliTest, PlanIsWrittenReadBackAndMeasured) {
  const fs::path plan = folder_ / "plan.json";
  const ProcessResult write = Preop("plan --out " + plan.string() +
                                    " --image ct.mha --trajectory 'SI left:10,20,30:10,20,70:7.3'"
                                    " --target 'apex:1,2,3' --target 'tip:4,6,3'");
  ASSERT_EQ(write.code, 0) << write.err;
  const SurgicalPlan loaded = LoadSurgicalPlan(plan);
  ASSERT_EQ(loaded.trajectories.size(), 1u);
  EXPECT_EQ(loaded.trajectories[0].name, "SI left");
  EXPECT_DOUBLE_EQ(loaded.trajectories[0].LengthMm(), 40.0);
  EXPECT_EQ(loaded.targets.size(), 2u);
  EXPECT_EQ(loaded.image, "ct.mha");
  const ProcessResult show = Preop("plan --show " + plan.string() + " --json");
  ASSERT_EQ(show.code, 0) << show.err;
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(show.out)["trajectories"][0]["length_mm"].get<double>(),
                   40);

  const ProcessResult measure = Preop("measure 3,0,0 0,0,0 0,4,0 --json");
  ASSERT_EQ(measure.code, 0) << measure.err;
  const nlohmann::json m = nlohmann::json::parse(measure.out);
  EXPECT_DOUBLE_EQ(m["distance_mm"].get<double>(), 3);
  EXPECT_DOUBLE_EQ(m["angle_deg"].get<double>(), 90);

  // A plan file with a wrong field is refused, naming the field.
  std::ofstream(folder_ / "bad.json")
      << R"({"format": "ostnav-plan", "version": 1, "coordinates": "LPS", "trajectories": [)"
      << R"({"name": "a", "entry": [0, 0, 0], "target": [0, 0], "diameter_mm": 2}]})";
  const ProcessResult bad = Preop("plan --show " + (folder_ / "bad.json").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("trajectories[0].target"), std::string::npos) << bad.err;
  // The same trajectory name twice is refused before anything is written.
  const ProcessResult twice = Preop("plan --out " + (folder_ / "p2.json").string() +
                                    " --trajectory a:0,0,0:0,0,1:2 --trajectory a:0,0,0:0,0,2:2");
  EXPECT_EQ(twice.code, 2);
  EXPECT_FALSE(fs::exists(folder_ / "p2.json"));
}

TEST(SurgicalPlanTest, MeasurementsAgainstClosedForms) {
  EXPECT_NEAR(AngleDegrees({1, 0, 0}, {0, 0, 0}, {1, 1, 0}), 45.0, 1e-12);
  EXPECT_NEAR(AngleDegrees({1, 0, 0}, {0, 0, 0}, {-1, 1e-9, 0}), 180.0, 1e-6);
  Trajectory a{"a", {0, 0, 0}, {0, 0, 10}, 2};
  Trajectory b{"b", {0, 0, 0}, {10, 0, 10}, 2};
  EXPECT_NEAR(AngleBetweenDegrees(a, b), 45.0, 1e-12);
  EXPECT_NEAR(DistanceToTrajectoryMm(a, {3, 4, 5}), 5.0, 1e-12);
  EXPECT_NEAR(DistanceToTrajectoryMm(a, {0, 0, 13}), 3.0, 1e-12);  // beyond the target
  EXPECT_NEAR(DistanceMm({1, 2, 3}, {4, 6, 3}), 5.0, 1e-12);
}

}  // namespace
}  // namespace ostnav::preop
