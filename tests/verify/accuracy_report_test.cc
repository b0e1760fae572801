// Error statistics against hand-computed values, and the report files: CSV rows, the JSON keys
// scripts rely on, an HTML page with one heat-map mark per hole; older reports kept. ASTM
// measurements and the HMD's overlay errors in the files when the context has them.
#include "verify/accuracy_report.h"
#include "verify/error_statistics.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace ostnav::verify {
namespace {

std::string Slurp(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) {
    ++n;
  }
  return n;
}

TEST(ErrorStatistics, MatchesHandComputedValuesAndSkipsNonFinite) {
  const ErrorStatistics s = Summarize({1.0, 2.0, 4.0, std::nan(""), INFINITY});
  EXPECT_EQ(s.count, 3);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.mean, 7.0 / 3);
  // Sample variance: ((4/3)^2 + (1/3)^2 + (5/3)^2) / 2 = 7/3.
  EXPECT_DOUBLE_EQ(s.sd, std::sqrt(7.0 / 3));
  EXPECT_DOUBLE_EQ(s.rms, std::sqrt(21.0 / 3));

  EXPECT_EQ(Summarize({}).count, 0);
  EXPECT_TRUE(std::isnan(Summarize({}).mean));
  EXPECT_EQ(Summarize({0.5}).sd, 0.0);
  // Small spreads around a large mean keep their digits (two-pass variance).
  const ErrorStatistics tight = Summarize({1e6 + 0.001, 1e6 - 0.001});
  EXPECT_NEAR(tight.sd, std::sqrt(2.0) * 0.001, 1e-9);
}

std::vector<HoleMeasurement> ThreeRegions() {
  std::vector<HoleMeasurement> holes;
  int id = 1;
  for (int region = 1; region <= 3; ++region) {
    for (int i = 0; i < 4; ++i) {
      HoleMeasurement taper;
      taper.hole_id = id++;
      taper.region = region;
      taper.x_mm = region * 40 + i * 8;
      taper.y_mm = i * 5;
      taper.distance_error_mm = 0.1 * region + 0.01 * i;
      holes.push_back(taper);
    }
    HoleMeasurement through;
    through.hole_id = id++;
    through.region = region;
    through.x_mm = region * 40;
    through.y_mm = 30;
    through.angle_error_deg = 0.5 * region;
    holes.push_back(through);
  }
  return holes;
}

TEST(AccuracyTable, GroupsByRegionAndTotals) {
  const AccuracyTable table = Tabulate(ThreeRegions());
  ASSERT_EQ(table.regions.size(), 3u);
  EXPECT_EQ(table.regions.at(2).distance_mm.count, 4);
  EXPECT_NEAR(table.regions.at(2).distance_mm.mean, 0.215, 1e-12);
  EXPECT_EQ(table.regions.at(2).angle_deg.count, 1);
  EXPECT_DOUBLE_EQ(table.regions.at(3).angle_deg.max, 1.5);
  EXPECT_EQ(table.total.distance_mm.count, 12);
  EXPECT_NEAR(table.total.distance_mm.mean, 0.215, 1e-12);
  EXPECT_DOUBLE_EQ(table.total.angle_deg.mean, 1.0);
  const std::string text = FormatAccuracyTable(table);
  EXPECT_NE(text.find("total"), std::string::npos);
  EXPECT_NE(text.find("0.215"), std::string::npos) << text;
}

TEST(AccuracyReport, WritesCsvJsonAndHtmlAndKeepsTheEarlierReport) {
  const std::filesystem::path folder =
      std::filesystem::temp_directory_path() / ("ostnav_report_test_" + std::to_string(getpid()));
  std::filesystem::remove_all(folder);
  ReportContext context;
  context.notes = {"simulated Vicra, 0.25 mm noise, seed 3"};
  context.stage_breakdown_mm = {{"tracker noise", 0.12}, {"registration", 0.08}};
  const std::vector<HoleMeasurement> holes = ThreeRegions();
  const ReportFiles files = WriteAccuracyReport(folder, holes, context);

  const std::string csv = Slurp(files.csv);
  EXPECT_EQ(Count(csv, "\n"), 1 + static_cast<int>(holes.size()));
  EXPECT_EQ(csv.rfind("hole_id,region,", 0), 0u);

  const nlohmann::json summary = nlohmann::json::parse(Slurp(files.json));
  for (const char* key : {"mean_distance_mm", "sd_distance_mm", "max_distance_mm", "mean_angle_deg",
                          "sd_angle_deg", "max_angle_deg", "regions"}) {
    EXPECT_TRUE(summary.contains(key)) << key;
  }
  EXPECT_NEAR(summary["mean_distance_mm"].get<double>(), 0.215, 1e-12);
  EXPECT_EQ(summary["regions"].size(), 3u);
  EXPECT_EQ(summary["regions"][0]["region"], 1);

  const std::string html = Slurp(files.html);
  // One heat-map circle per measurement (12 taper + 3 through holes), escaped notes, breakdown.
  EXPECT_EQ(Count(html, "<circle"), 15);
  EXPECT_NE(html.find("tracker noise"), std::string::npos);
  EXPECT_NE(html.find("seed 3"), std::string::npos);

  WriteAccuracyReport(folder, holes, context);  // a second run keeps the first
  EXPECT_TRUE(std::filesystem::exists(folder / "summary.json.1"));
  std::filesystem::remove_all(folder);
}

TEST(AccuracyReport, NoMeasurementsGiveNullsNotNaNs) {
  const nlohmann::json summary = nlohmann::json::parse(AccuracySummaryJson(Tabulate({})));
  EXPECT_TRUE(summary["mean_distance_mm"].is_null());
  EXPECT_TRUE(summary["regions"].empty());
}

TEST(AccuracyReport, AstmAndHmdSectionsWithoutS1Holes) {
  const std::filesystem::path folder =
      std::filesystem::temp_directory_path() / ("ostnav_astm_report_" + std::to_string(getpid()));
  std::filesystem::remove_all(folder);
  AstmEvaluation astm;
  AstmResult centre;
  centre.placement = "centre";
  centre.single_point = {54, 0.11, 0.18, 0.37};
  centre.point_distance = {459, -0.03, 0.12, 0.38};
  centre.repeatability = {10, 0.07, 0.14, 0.2};
  centre.orientation = {17, 0.04, 0.23, 0.5};
  centre.orientation_max_tilt_deg = 40;
  centre.orientation_bins = {{0, 5, 1, 0.2}, {5, 15, 4, std::nan("")}};
  astm.placements = {centre};
  astm.total = centre;
  astm.total.placement = "all";
  astm.samples = {{"centre", "point", "17", 1, std::nan(""), 0.25},
                  {"centre", "distance", "17-42", 1, std::nan(""), -0.05},
                  {"centre", "orientation", "60", 3, 20.0, 0.3}};
  ReportContext context;
  context.astm = astm;
  OverlayStatistics overlay;
  overlay.mm = Summarize({0.2, 0.4});
  overlay.px = Summarize({1.0, 2.0});
  overlay.mean_depth_mm = 450;
  context.hmd_overlay = {{"HMD: SPAAM eye calibration alone", overlay}};
  const ReportFiles files = WriteAccuracyReport(folder, {}, context);

  const std::string csv = Slurp(files.astm_csv);
  EXPECT_EQ(Count(csv, "\n"), 4);
  EXPECT_NE(csv.find("\"centre\",distance,17-42,1,,-0.05"), std::string::npos) << csv;
  EXPECT_NE(csv.find("orientation,60,3,20.000,0.3"), std::string::npos) << csv;
  const nlohmann::json summary = nlohmann::json::parse(Slurp(files.json));
  const nlohmann::json& total = summary["astm"]["total"];
  EXPECT_EQ(total["placement"], "all");
  EXPECT_DOUBLE_EQ(total["point_distance"]["bias_mm"].get<double>(), -0.03);
  EXPECT_EQ(total["single_point"]["count"], 54);
  EXPECT_TRUE(total["orientation_bins"][1]["mean_offset_mm"].is_null());  // NaN -> null
  EXPECT_EQ(summary["astm"]["placements"].size(), 1u);
  EXPECT_EQ(summary["astm"], nlohmann::json::parse(AstmSummaryJson(astm)));

  const std::string html = Slurp(files.html);
  EXPECT_EQ(html.find("Errors per region"), std::string::npos);  // no S1 holes
  EXPECT_EQ(Count(html, "<circle"), 0);
  EXPECT_NE(html.find("ASTM F2554 measurements"), std::string::npos);
  EXPECT_NE(html.find("HMD: SPAAM eye calibration alone"), std::string::npos);
  EXPECT_NE(html.find("0.300 (max 0.400)"), std::string::npos) << html;  // mean overlay mm
  const std::string text = FormatAstmTable(astm);
  EXPECT_NE(text.find("point-to-point distance"), std::string::npos) << text;
  EXPECT_NE(text.find("-0.030"), std::string::npos) << text;
  std::filesystem::remove_all(folder);
}

}  // namespace
}  // namespace ostnav::verify
