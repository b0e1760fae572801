#pragma once
// The verification report: what a technician reads after an accuracy run, and what scripts and
// CI check.
//  - FormatAccuracyTable: the S1 table as text (region, then distance max/min/mean/sd, then angle
//    max/min/mean/sd), for the terminal;
//  - AccuracySummaryJson: the totals under the keys mean_distance_mm, sd_distance_mm,
//    max_distance_mm, mean_angle_deg, sd_angle_deg, max_angle_deg, plus "regions" (one object per
//    region with the same keys and "region") and "holes" counts;
//  - WriteAccuracyReport: a folder with holes.csv (every hole), summary.json and report.html (the
//    table, the error of every hole drawn on the block layout as a heat map, histograms), each
//    written atomically (an earlier report in the folder is kept as name.N);
//  - with ASTM F2554 measurements (verify/astm_evaluation.h) in the context: astm.csv (every
//    measurement), an "astm" object in summary.json (AstmSummaryJson) and the ASTM tables on the
//    page; FormatAstmTable prints them for the terminal;
//  - with the HMD's share (verify/hmd_overlay.h) in the context: overlay errors (mm at the
//    target's depth and pixels) beside the per-stage breakdown.
// A report of ASTM measurements only (no S1 holes) leaves the S1 sections out of the page.

#include "verify/astm_evaluation.h"
#include "verify/error_statistics.h"
#include "verify/hmd_overlay.h"

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace ostnav::verify {

struct ReportContext {
  std::string title = "ostnav accuracy verification";
  std::string protocol = "S1 accuracy block";
  // Free lines shown under the title (tracker, noise, seed, calibration versions ...).
  std::vector<std::string> notes;
  // Where the error comes from, when known (simulation): stage name and its share of the mean
  // distance error in mm, e.g. {"tracker noise", 0.21}.
  std::vector<std::pair<std::string, double>> stage_breakdown_mm;
  // The HMD's share, when simulated: stage name and the overlay error of the targets.
  std::vector<std::pair<std::string, OverlayStatistics>> hmd_overlay;
  // The ASTM F2554 measurements, when the session made them.
  std::optional<AstmEvaluation> astm;
};

std::string FormatAccuracyTable(const AccuracyTable& table);
std::string AccuracySummaryJson(const AccuracyTable& table);
// The "astm" object: "placements" (one object per placement, then "total"), each with
// "placement" and single_point, point_distance, repeatability, orientation as
// {count, bias_mm, precision_mm, max_mm}, orientation_max_tilt_deg and orientation_bins
// [{from_deg, to_deg, count, mean_offset_mm}]; plus "total" and "warnings". JSON text.
std::string AstmSummaryJson(const AstmEvaluation& astm);
std::string FormatAstmTable(const AstmEvaluation& astm);

struct ReportFiles {
  std::filesystem::path csv, json, html;
  std::filesystem::path astm_csv;  // empty without ASTM measurements
};

// Creates the folder if needed. Throws std::runtime_error (IoError from core/atomic_file.h)
// naming the file that could not be written.
ReportFiles WriteAccuracyReport(const std::filesystem::path& folder,
                                const std::vector<HoleMeasurement>& holes,
                                const ReportContext& context = {});

}  // namespace ostnav::verify
