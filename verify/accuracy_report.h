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
//    written atomically (an earlier report in the folder is kept as name.N).

#include "verify/error_statistics.h"

#include <filesystem>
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
};

std::string FormatAccuracyTable(const AccuracyTable& table);
std::string AccuracySummaryJson(const AccuracyTable& table);

struct ReportFiles {
  std::filesystem::path csv, json, html;
};

// Creates the folder if needed. Throws std::runtime_error (IoError from core/atomic_file.h)
// naming the file that could not be written.
ReportFiles WriteAccuracyReport(const std::filesystem::path& folder,
                                const std::vector<HoleMeasurement>& holes,
                                const ReportContext& context = {});

}  // namespace ostnav::verify
