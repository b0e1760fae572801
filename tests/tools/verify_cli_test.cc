// ostnav-verify --simulate run as a real program: the S1 protocol in the virtual operating room
// with Vicra-like noise (0.25 mm RMS per marker) meets the limits (mean distance error
// under 0.5 mm, mean angular error under 0.6 degrees), a 2 mm tip error injected on purpose is
// caught (the mean distance error passes 1 mm and the report says FAILED), a seed gives the same
// report every time, and a wrong command line is refused with exit code 2. The ASTM F2554
// measurements (both protocols by default) are zero on exact tracking, small and consistent
// under Vicra noise, and catch the 2 mm tip error as well; the HMD's share (SPAAM on both eyes)
// stays under DESIGN.md's 2 mm at the target.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace ostnav {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

const std::string kVerify = std::string(OSTNAV_BINARY_DIR) + "/bin/ostnav-verify";

std::string ReadFile(const fs::path& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

struct Outcome {
  int exit_code = -1;
  std::string out, err;
};

class VerifyCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("ostnav_verify_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  Outcome Verify(const std::string& arguments) const {
    const std::string out = Path("stdout.txt"), err = Path("stderr.txt");
    const std::string command =
        kVerify + " " + arguments + " > '" + out + "' 2> '" + err + "' < /dev/null";
    const int status = std::system(command.c_str());
    Outcome o;
    o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    o.out = ReadFile(out);
    o.err = ReadFile(err);
    return o;
  }

  fs::path dir_;
};

TEST_F(VerifyCli, VicraNoiseMeetsTheLimitsAndWritesTheReport) {
  const Outcome o = Verify("--simulate --noise-mm 0.25 --seed 1 --json --out '" + Path("r") + "'");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const Json summary = Json::parse(o.out);
  for (const char* key : {"mean_distance_mm", "sd_distance_mm", "max_distance_mm", "mean_angle_deg",
                          "sd_angle_deg", "max_angle_deg"}) {
    EXPECT_TRUE(summary.contains(key)) << key;
  }
  const double mean_distance = summary["mean_distance_mm"].get<double>();
  const double mean_angle = summary["mean_angle_deg"].get<double>();
  std::cout << "[ measured ] mean distance " << mean_distance << " mm, mean angle " << mean_angle
            << " deg; stages " << summary["stages"].dump() << "\n";
  EXPECT_LT(mean_distance, 0.5);
  EXPECT_LT(mean_angle, 0.6);
  // Not zero either: the noise is there.
  EXPECT_GT(mean_distance, 0.05);
  EXPECT_GT(mean_angle, 0.01);
  EXPECT_EQ(summary["regions"].size(), 9u);
  EXPECT_TRUE(summary["acceptance"]["passed"].get<bool>());
  EXPECT_TRUE(summary["registration"]["accepted"].get<bool>());
  // Each stage adds error (the same recording, the truth in place of the later stages): the
  // noise alone gives the least.
  ASSERT_EQ(summary["stages"].size(), 3u);
  const double noise_only = summary["stages"][0]["mean_distance_mm"].get<double>();
  EXPECT_GT(noise_only, 0.05);
  EXPECT_LE(noise_only, mean_distance + 1e-9);

  // The folder: every hole in the CSV, the same totals in summary.json, the page.
  const std::string csv = ReadFile(Path("r/holes.csv"));
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 131);  // header + 100 + 30
  const Json written = Json::parse(ReadFile(Path("r/summary.json")));
  EXPECT_DOUBLE_EQ(written["mean_distance_mm"].get<double>(), mean_distance);
  const std::string html = ReadFile(Path("r/report.html"));
  EXPECT_NE(html.find("PASSED the acceptance limits"), std::string::npos);
  EXPECT_NE(html.find("tracker noise only"), std::string::npos);
  EXPECT_NE(o.err.find("simulating the session"), std::string::npos);  // progress on stderr

  // ASTM F2554, pooled over the 3 placements: the tracker's noise is there, averaged by the
  // 1 s touches (the S1 targets above: mean 0.1-0.5 mm), and no stage is broken.
  const Json& astm = summary["astm"]["total"];
  std::cout << "[ measured ] ASTM " << astm.dump() << "\n";
  ASSERT_EQ(summary["astm"]["placements"].size(), 3u);
  EXPECT_EQ(astm["single_point"]["count"].get<int>(), 3 * 18 * 3);
  EXPECT_EQ(astm["point_distance"]["count"].get<int>(), 3 * 3 * 153);
  for (const char* m : {"single_point", "repeatability", "orientation"}) {
    EXPECT_GT(astm[m]["precision_mm"].get<double>(), 0.05) << m;
    EXPECT_LT(astm[m]["precision_mm"].get<double>(), 0.35) << m;
    EXPECT_LT(astm[m]["bias_mm"].get<double>(), 0.25) << m;
  }
  // A distance has two touches' noise but no registration: unbiased.
  EXPECT_LT(std::abs(astm["point_distance"]["bias_mm"].get<double>()), 0.05);
  EXPECT_LT(astm["point_distance"]["precision_mm"].get<double>(), 0.3);
  // One process: single points and repeated touches of one point have one precision.
  EXPECT_NEAR(astm["single_point"]["precision_mm"].get<double>(),
              astm["repeatability"]["precision_mm"].get<double>(), 0.1);
  EXPECT_GT(astm["orientation_max_tilt_deg"].get<double>(), 38);
  EXPECT_TRUE(summary["acceptance"]["astm_passed"].get<bool>());
  const std::string astm_csv = ReadFile(Path("r/astm.csv"));
  // header + 162 points + 1377 distances + 30 repeatability + 51 orientation holds
  EXPECT_EQ(std::count(astm_csv.begin(), astm_csv.end(), '\n'), 1 + 162 + 1377 + 30 + 51);
  EXPECT_NE(html.find("ASTM F2554 measurements"), std::string::npos);
  EXPECT_TRUE(written.contains("astm"));

  // The HMD's share: both eyes calibrated with 2 px pointing noise, targets about 45 cm away.
  const Json& hmd = summary["hmd"];
  const double spaam_mm = hmd["eye_calibration"]["mean_overlay_mm"].get<double>();
  EXPECT_GT(spaam_mm, 0.02);
  EXPECT_LT(spaam_mm, 2.0);
  EXPECT_LT(hmd["as_seen"]["mean_overlay_mm"].get<double>(), 2.0);
  EXPECT_NEAR(hmd["mean_target_depth_mm"].get<double>(), 450, 50);
  EXPECT_NE(html.find("HMD: SPAAM eye calibration alone"), std::string::npos);
}

TEST_F(VerifyCli, AstmAloneOnExactTrackingMeasuresNoError) {
  const Outcome o = Verify(
      "--simulate --protocol astm --noise-mm 0 --pointing-noise-px 0 --json "
      "--out '" +
      Path("r") + "'");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const Json summary = Json::parse(o.out);
  EXPECT_EQ(summary["protocol"], "astm");
  EXPECT_TRUE(summary["stages"].empty());  // no S1 holes were touched
  EXPECT_EQ(summary["distance_count"].get<int>(), 0);
  for (const Json& placement : summary["astm"]["placements"]) {
    for (const char* m : {"single_point", "point_distance", "repeatability", "orientation"}) {
      EXPECT_LT(std::abs(placement[m]["bias_mm"].get<double>()), 0.01) << m;
      EXPECT_LT(placement[m]["precision_mm"].get<double>(), 0.01) << m;
    }
  }
  EXPECT_LT(summary["hmd"]["eye_calibration"]["max_overlay_mm"].get<double>(), 1e-3);
  const std::string html = ReadFile(Path("r/report.html"));
  EXPECT_EQ(html.find("Errors per region"), std::string::npos);
  EXPECT_NE(html.find("ASTM F2554 measurements"), std::string::npos);
}

TEST_F(VerifyCli, AnInjectedTwoMillimetreTipErrorFailsTheAcceptanceLimit) {
  const Outcome o =
      Verify("--simulate --seed 1 --inject-tip-error-mm 2 --json --out '" + Path("r") + "'");
  EXPECT_EQ(o.exit_code, 2) << o.err;
  const Json summary = Json::parse(o.out);
  const double mean_distance = summary["mean_distance_mm"].get<double>();
  std::cout << "[ measured ] with a 2 mm tip error: mean distance " << mean_distance << " mm\n";
  // Well past the 0.5 mm limit (the registration, made with the same wrong tip, absorbs part).
  EXPECT_GT(mean_distance, 1.0);
  EXPECT_FALSE(summary["acceptance"]["passed"].get<bool>());
  // The breakdown shows where it happened: the calibration stage.
  EXPECT_LT(summary["stages"][0]["mean_distance_mm"].get<double>(), 0.5);
  EXPECT_GT(summary["stages"][1]["mean_distance_mm"].get<double>(), 1.5);
  EXPECT_NE(ReadFile(Path("r/report.html")).find("FAILED the acceptance limits"),
            std::string::npos);
  EXPECT_NE(o.err.find("FAILED"), std::string::npos);
  // ASTM catches it too: the tip turns with the stylus, so repeated touches, holds at other
  // orientations and distances spread by about the tip error.
  const Json& astm = summary["astm"]["total"];
  std::cout << "[ measured ] ASTM with a 2 mm tip error: " << astm.dump() << "\n";
  EXPECT_FALSE(summary["acceptance"]["astm_passed"].get<bool>());
  EXPECT_GT(astm["orientation"]["precision_mm"].get<double>(), 1.0);
  EXPECT_GT(astm["repeatability"]["precision_mm"].get<double>(), 1.0);
  EXPECT_GT(astm["point_distance"]["precision_mm"].get<double>(), 1.0);
  EXPECT_GT(astm["single_point"]["bias_mm"].get<double>(), 0.5);
}

TEST_F(VerifyCli, TheSameSeedGivesTheSameReportAndAnotherSeedAnother) {
  const Outcome a = Verify("--simulate --seed 7 --out '" + Path("a") + "'");
  const Outcome b = Verify("--simulate --seed 7 --out '" + Path("b") + "'");
  const Outcome c = Verify("--simulate --seed 8 --out '" + Path("c") + "'");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_NE(a.out.find("total"), std::string::npos);  // the table
  EXPECT_EQ(ReadFile(Path("a/holes.csv")), ReadFile(Path("b/holes.csv")));
  EXPECT_EQ(ReadFile(Path("a/summary.json")), ReadFile(Path("b/summary.json")));
  EXPECT_NE(ReadFile(Path("a/holes.csv")), ReadFile(Path("c/holes.csv")));
}

TEST_F(VerifyCli, AWrongCommandLineIsRefusedWithTheReason) {
  Outcome o = Verify("--simulate --noise-mm -1 --out '" + Path("r") + "'");
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.err.find("--noise-mm"), std::string::npos) << o.err;
  o = Verify("--simulate");
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.err.find("--out"), std::string::npos) << o.err;
  o = Verify("--out '" + Path("r") + "'");
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.err.find("--simulate"), std::string::npos) << o.err;
  o = Verify("--simulate --protocol s2 --out '" + Path("r") + "'");
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.err.find("--protocol"), std::string::npos) << o.err;
  o = Verify("--simulate --seed x --out '" + Path("r") + "'");
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_FALSE(fs::exists(Path("r")));  // nothing written
}

}  // namespace
}  // namespace ostnav
