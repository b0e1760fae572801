// ostnav-calibrate: calibration and registration offline, on recordings and point files.
//
//   ostnav-calibrate pivot --recording F.igs.mha --tool StylusToTracker
//                          [--reference ReferenceToTracker] [--frames A:B] [--json]
//   ostnav-calibrate axis --recording F.igs.mha --tool ... [--reference ...] [--frames A:B]
//                         (--tip X,Y,Z | --pivot-recording P.igs.mha) [--json]
//   ostnav-calibrate register-points --fixed F.csv --moving M.csv [--targets T.csv]
//                                    [--fle-mm 0.25] [--json]
//   ostnav-calibrate register-surface --points P.csv --surface S.stl [--initial T.txt] [--json]
//
// The numbers come from the libraries (calibration/, registration/); this file only reads the
// files, calls them and prints. Exit codes: 0 success; 2 refused input (RefusedInput: the data
// cannot give a trustworthy answer; the reason on stderr), which includes a pivot that is not
// confident and an ICP that did not converge: their numbers are still printed, for diagnosis,
// with a warning; 1 any other error (a file that is missing, empty or cannot be parsed, a bad
// command line, which also prints the usage).
#include "calibration/axis_calibration.h"
#include "calibration/calibration_board.h"
#include "calibration/camera_calibration.h"
#include "calibration/hand_eye.h"
#include "calibration/pivot_calibration.h"
#include "calibration/rig_calibration.h"
#include "calibration/tag_corners.h"
#include "core/refused_input.h"
#include "core/rigid_transform.h"
#include "core/sequence_file.h"
#include "core/split.h"
#include "core/tag_layout.h"
#include "core/timed_pose.h"
#include "core/transform_name.h"
#include "core/transform_repository.h"
#include "registration/closest_point.h"
#include "registration/icp.h"
#include "registration/paired_point.h"
#include "registration/point_csv.h"
#include "registration/triangle_mesh.h"
#include "tools/cli/options.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#ifdef OSTNAV_HMD_WIZARD
#include "tools/wizards/hmd_wizard.h"
#endif
#ifdef OSTNAV_LIVE_WIZARDS
#include "tools/wizards/live_wizards.h"
#endif

namespace {

using ostnav::RefusedInput;
using ostnav::Rigid3;
using Json = nlohmann::ordered_json;

constexpr const char* kUsage = R"(usage:
  ostnav-calibrate pivot --recording F.igs.mha --tool StylusToTracker
                         [--reference ReferenceToTracker] [--frames A:B] [--json]
      tip offset (mm, tool frame) and pivot point (mm, reference frame, or tracker frame without
      --reference) from a pivot recording; frames where the tool or the reference is not OK are
      skipped and counted.
  ostnav-calibrate axis --recording F.igs.mha --tool StylusToTracker [--reference ...]
                        [--frames A:B] (--tip X,Y,Z | --pivot-recording P.igs.mha) [--json]
      shaft direction (tool frame, from the tip towards the markers) from a spin recording, and
      StylusTipToStylus; the tip comes from --tip (mm, tool frame) or from a pivot calibration of
      P.igs.mha with the same --tool and --reference (all its frames).
  ostnav-calibrate register-points --fixed F.csv --moving M.csv [--targets T.csv]
                                   [--fle-mm 0.25] [--json]
      MovingToFixed from paired points (rows x,y,z or name,x,y,z; paired by name when both files
      have names, by order when neither has), FRE, residuals, leave-one-out, and the predicted
      TRE at the targets (fixed frame) from --fle-mm or, without it, the FLE estimated from FRE.
  ostnav-calibrate register-surface --points P.csv --surface S.stl [--initial T.txt] [--json]
      PointsToSurface by ICP onto a mesh (.stl .obj .ply .vtp .vtk); --initial is a file of 16
      row-major numbers (default: identity).
  ostnav-calibrate live pivot|axis|points|surface|hand-eye|camera --server HOST:PORT --secret-file F ...
      live calibration wizards against ostnav-server (ostnav-calibrate live --help)
  ostnav-calibrate hmd [options]
      SPAAM eye calibration of an optical see-through HMD (ostnav-calibrate hmd --help)
  ostnav-calibrate camera --images DIR --board BOARD --out FILE.json [--min-views 10]
                          [--fix-k3] [--json]
      camera intrinsics (fx fy cx cy, distortion k1 k2 p1 p2 k3, RMS and per-image reprojection
      errors) from the images of DIR, saved to FILE.json (the previous version kept as FILE.json.N);
      images where the board is not found are rejected by name. BOARD is one of
        chessboard:COLSxROWS:SQUARE_MM          COLSxROWS inner corners
        charuco:COLSxROWS:SQUARE_MM:MARKER_MM[:DICT]   squares; DICT default DICT_5X5_100
        aprilgrid:COLSxROWS:TAG_MM:SPACING_MM   tag36h11 ids 0.. row by row
  ostnav-calibrate rig --images DIR_A,DIR_B[,...] --intrinsics A.json,B.json[,...] --layout L.json
                       --out RIG.json [--cameras CamA,CamB,...] [--rig-frame Rig] [--json]
      extrinsics of a camera rig from images of a tag body (layout L.json) taken at the same
      instants (the same file name in every folder): CamAToRig (identity: the rig frame is the
      first camera's), CamBToRig, ... saved as static transforms in RIG.json.
  ostnav-calibrate hand-eye --recording F.igs.mha --tracker ReferenceToTracker
                            --camera ReferenceTagsToCamA [--out CamAToTracker.json] [--json]
      where the camera is in the tracker's frame (CamAToTracker) and where the tags sit on the
      marker body (ReferenceTagsToReference), from frames where both are OK (AX = YB, closed form
      then Ceres), saved as static transforms; refuses too little or one-axis rotation.
  --frames A:B   inclusive and zero-based, as frame indices appear in sequence files
  --json         one JSON object on stdout instead of the table
exit codes: 0 success; 2 refused input, with the reason on stderr (too little rotation, collinear
points, ...), also a pivot that is not confident or an ICP that did not converge: the numbers are
printed, with a warning, but must not be used; 1 other errors: a file that is missing, empty or
malformed (a CSV field that is not a finite number, NaN included, names its file and line), a
bad command line)
)";

// A wrong command line: exit 1 with the usage.
using ostnav::cli::UsageError;

// A result that was computed but must not be trusted (exit 2). Its numbers have been printed.
class UntrustedResult : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// ----------------------------------------------------------------------------------------------
// Command line

constexpr const char* kJsonHelp = "one JSON object on stdout instead of the table";

// A subcommand's options parsed; nullopt when --help was asked for, after printing the
// subcommand's synopsis and its declared options.
std::optional<ostnav::cli::ParsedOptions> ParseSubcommand(const std::string& synopsis,
                                                          const ostnav::cli::OptionSet& options,
                                                          const std::vector<std::string>& args) {
  ostnav::cli::ParsedOptions parsed = options.Parse(args);
  if (!parsed.help()) return parsed;
  std::cout << "usage: ostnav-calibrate " << synopsis << "\n" << options.Help();
  return std::nullopt;
}

// "12.5,-4,-158" -> a vector.
Eigen::Vector3d ParseVector3(const std::string& option, const std::string& text) {
  const std::vector<double> xyz = ostnav::cli::ParseNumbers(option, text, 3);
  return {xyz[0], xyz[1], xyz[2]};
}

// Inclusive zero-based frame range.
struct FrameRange {
  std::size_t first = 0;
  std::size_t last = 0;
};

std::size_t ParseFrameIndex(const std::string& range, const std::string& text) {
  const bool digits = !text.empty() && std::all_of(text.begin(), text.end(),
                                                   [](char c) { return c >= '0' && c <= '9'; });
  if (!digits || text.size() > 9) {
    throw UsageError("--frames " + range + ": '" + text +
                     "' is not a frame index (A:B, zero-based, inclusive)");
  }
  return std::stoul(text);
}

// "A:B" checked against a recording of `frame_count` frames; all frames when absent.
FrameRange ParseFrameRange(const std::optional<std::string>& text, std::size_t frame_count) {
  if (!text) return {0, frame_count == 0 ? 0 : frame_count - 1};
  const std::size_t colon = text->find(':');
  if (colon == std::string::npos) {
    throw UsageError("--frames " + *text + ": expected A:B (zero-based, inclusive)");
  }
  FrameRange range{ParseFrameIndex(*text, text->substr(0, colon)),
                   ParseFrameIndex(*text, text->substr(colon + 1))};
  if (range.first > range.last) {
    throw UsageError("--frames " + *text + ": the first frame is after the last");
  }
  if (range.last >= frame_count) {
    throw UsageError("--frames " + *text + ": the recording has " + std::to_string(frame_count) +
                     " frames (0 to " + std::to_string(frame_count == 0 ? 0 : frame_count - 1) +
                     ")");
  }
  return range;
}

// ----------------------------------------------------------------------------------------------
// Recordings

// The poses of --tool relative to --reference, one per frame of the range; a frame where either
// transform is missing or not OK becomes a non-OK pose, which the calibrations skip and count.
struct ToolPoses {
  std::string tool_frame;       // "Stylus"
  std::string reference_frame;  // "Reference", or "Tracker" without --reference
  std::size_t frame_count = 0;  // in the file
  FrameRange range;
  std::vector<ostnav::TimedPose> tool_to_reference;
};

ToolPoses ReadToolPoses(const std::string& path, const std::string& tool,
                        const std::optional<std::string>& reference,
                        const std::optional<std::string>& frames) {
  ostnav::TransformName tool_name("A", "B");
  try {
    tool_name = ostnav::TransformName::Parse(tool);
  } catch (const ostnav::TransformNameError& e) {
    throw UsageError("--tool " + tool + ": " + e.what());
  }
  ToolPoses result;
  result.tool_frame = tool_name.from();
  result.reference_frame = tool_name.to();
  if (reference) {
    ostnav::TransformName reference_name("A", "B");
    try {
      reference_name = ostnav::TransformName::Parse(*reference);
    } catch (const ostnav::TransformNameError& e) {
      throw UsageError("--reference " + *reference + ": " + e.what());
    }
    if (reference_name.to() != tool_name.to()) {
      throw UsageError("--tool " + tool + " and --reference " + *reference +
                       " must map into the same frame (" + tool_name.to() + " vs " +
                       reference_name.to() + ")");
    }
    result.reference_frame = reference_name.from();
  }

  const ostnav::Sequence sequence = ostnav::ReadSequenceFile(path);
  result.frame_count = sequence.frames.size();
  if (sequence.frames.empty()) throw RefusedInput(path + ": the recording has no frames");
  result.range = ParseFrameRange(frames, sequence.frames.size());

  bool tool_seen = false;
  bool reference_seen = !reference;
  for (const ostnav::SequenceFrame& frame : sequence.frames) {
    tool_seen = tool_seen || frame.FindTransform(tool) != nullptr;
    reference_seen = reference_seen || frame.FindTransform(*reference) != nullptr;
  }
  for (const auto& [seen, name] :
       {std::pair{tool_seen, tool}, std::pair{reference_seen, reference.value_or("")}}) {
    if (seen) continue;
    std::string names;
    for (const ostnav::SequenceTransform& t : sequence.frames.front().transforms) {
      names += names.empty() ? "" : ", ";
      names += t.name;
    }
    throw std::runtime_error(path + ": no frame has a transform " + name + " (frame 0 has: " +
                             (names.empty() ? std::string("none") : names) + ")");
  }

  for (std::size_t f = result.range.first; f <= result.range.last; ++f) {
    ostnav::TimedPose pose;
    pose.timestamp_s = sequence.frames[f].timestamp_s;
    pose.status = ostnav::PoseStatus::kMissing;
    const std::optional<Rigid3> tool_to_tracker = sequence.OkTransform(f, tool);
    if (!reference) {
      if (tool_to_tracker) {
        pose.status = ostnav::PoseStatus::kOk;
        pose.transform = *tool_to_tracker;
      }
    } else {
      const std::optional<Rigid3> reference_to_tracker = sequence.OkTransform(f, *reference);
      if (tool_to_tracker && reference_to_tracker) {
        pose.status = ostnav::PoseStatus::kOk;
        pose.transform = reference_to_tracker->inverse(Eigen::Isometry) * *tool_to_tracker;
      }
    }
    result.tool_to_reference.push_back(pose);
  }
  return result;
}

// ----------------------------------------------------------------------------------------------
// Printing

Json JsonVector(const Eigen::Vector3d& v) {
  return Json::array({v.x(), v.y(), v.z()});
}
Json JsonRowMajor(const Rigid3& transform) {
  const ostnav::RowMajor16 values = ostnav::ToRowMajor(transform);
  return Json(std::vector<double>(values.begin(), values.end()));
}
// JSON has no infinity: a leave-one-out distance that does not exist is null.
Json JsonNumbers(const std::vector<double>& values) {
  Json array = Json::array();
  for (double v : values) array.push_back(std::isfinite(v) ? Json(v) : Json(nullptr));
  return array;
}

std::string Fixed(double value, int decimals = 3) {
  if (!std::isfinite(value)) return "n/a";
  std::ostringstream s;
  s << std::fixed << std::setprecision(decimals) << value;
  return s.str();
}
std::string Text(const Eigen::Vector3d& v, int decimals = 3) {
  return Fixed(v.x(), decimals) + "  " + Fixed(v.y(), decimals) + "  " + Fixed(v.z(), decimals);
}

// One "  label    value" row of a table.
void Row(const std::string& label, const std::string& value) {
  std::cout << "  " << std::left << std::setw(36) << label << value << "\n";
}

void RowMajorRows(const std::string& label, const Rigid3& transform) {
  const ostnav::RowMajor16 m = ostnav::ToRowMajor(transform);
  std::string all;
  for (double v : m) {
    all += all.empty() ? "" : " ";
    all += ostnav::FormatShortest(v);
  }
  Row(label + " (16 row-major)", all);
}

struct Summary {
  double median = 0, p95 = 0, max = 0;
};
Summary Summarize(std::vector<double> values) {
  Summary s;
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  auto at = [&](double q) {
    return values[static_cast<std::size_t>(
        std::lround(q * static_cast<double>(values.size() - 1)))];
  };
  s.median = at(0.5);
  s.p95 = at(0.95);
  s.max = values.back();
  return s;
}

std::string RangeText(const ToolPoses& poses) {
  return std::to_string(poses.range.first) + ":" + std::to_string(poses.range.last) + " of " +
         std::to_string(poses.frame_count);
}

// The options ReadToolPoses reads: pivot's and axis's.
void DeclareToolPoses(ostnav::cli::OptionSet& options) {
  options.Required("--recording", "F.igs.mha", "the tracking recording")
      .Required("--tool", "StylusToTracker", "the tool's transform in the recording")
      .Value("--reference", "ReferenceToTracker",
             "results relative to this tool (default: the tracker)")
      .Value("--frames", "A:B", "only frames A to B (inclusive, zero-based)");
}

// ----------------------------------------------------------------------------------------------
// pivot

int Pivot(const std::vector<std::string>& args) {
  ostnav::cli::OptionSet options;
  DeclareToolPoses(options);
  options.Flag("--json", kJsonHelp);
  const auto a = ParseSubcommand("pivot --recording F.igs.mha --tool StylusToTracker [options]",
                                 options, args);
  if (!a) return 0;
  const std::string recording = a->Required("--recording");
  const std::string tool = a->Required("--tool");
  const ToolPoses poses = ReadToolPoses(recording, tool, a->Get("--reference"), a->Get("--frames"));
  const ostnav::calibration::PivotResult r =
      ostnav::calibration::CalibratePivot(poses.tool_to_reference);

  const std::string quality = r.confident() ? "good" : "poor";
  if (a->Flag("--json")) {
    Json j;
    j["recording"] = recording;
    j["tool"] = tool;
    j["reference_frame"] = poses.reference_frame;
    j["frames"] = {poses.range.first, poses.range.last};
    j["tip_offset_mm"] = JsonVector(r.tip_in_tool_mm);
    j["pivot_point_mm"] = JsonVector(r.pivot_in_reference_mm);
    j["rms_mm"] = r.rms_mm;
    j["residuals_mm"] = JsonNumbers(r.residual_mm);
    j["inliers"] = r.inlier_count;
    j["usable"] = r.usable_count;
    j["skipped"] = r.skipped_count;
    j["rotation_spread_deg"] = r.rotation_spread_deg;
    j["method"] = std::string(ostnav::calibration::ToString(r.method));
    j["refined"] = r.refined;
    j["quality"] = quality;
    j["confident"] = r.confident();
    j["quality_reason"] = r.quality_reason;
    std::cout << j.dump(2) << "\n";
  } else {
    const Summary residuals = Summarize(r.residual_mm);
    std::cout << "pivot calibration: " << tool << " in the " << poses.reference_frame
              << " frame, frames " << RangeText(poses) << " of " << recording << "\n";
    Row("tip offset (mm, " + poses.tool_frame + " frame)", Text(r.tip_in_tool_mm));
    Row("pivot point (mm, " + poses.reference_frame + " frame)", Text(r.pivot_in_reference_mm));
    Row("RMS over inliers (mm)", Fixed(r.rms_mm));
    Row("residuals median / 95% / max (mm)",
        Fixed(residuals.median) + " / " + Fixed(residuals.p95) + " / " + Fixed(residuals.max));
    Row("inliers",
        std::to_string(r.inlier_count) + " of " + std::to_string(r.usable_count) + " usable poses");
    Row("skipped (not OK)", std::to_string(r.skipped_count));
    Row("rotation spread (deg)", Fixed(r.rotation_spread_deg, 1));
    Row("method", std::string(ostnav::calibration::ToString(r.method)) +
                      (r.refined ? " + Ceres refinement" : ""));
    Row("quality", quality + (r.confident() ? "" : ": " + r.quality_reason));
  }
  if (!r.confident()) {
    throw UntrustedResult("pivot: POOR PIVOT, do not use this tip: " + r.quality_reason);
  }
  return 0;
}

// ----------------------------------------------------------------------------------------------
// axis

int Axis(const std::vector<std::string>& args) {
  ostnav::cli::OptionSet options;
  DeclareToolPoses(options);
  options.Value("--tip", "X,Y,Z", "the tip (mm, tool frame)")
      .Value("--pivot-recording", "P.igs.mha", "or the tip from a pivot calibration of P")
      .Flag("--json", kJsonHelp);
  const auto a = ParseSubcommand(
      "axis --recording F.igs.mha --tool StylusToTracker (--tip X,Y,Z | --pivot-recording P) "
      "[options]",
      options, args);
  if (!a) return 0;
  const std::string recording = a->Required("--recording");
  const std::string tool = a->Required("--tool");
  const std::optional<std::string> tip_text = a->Get("--tip");
  const std::optional<std::string> pivot_recording = a->Get("--pivot-recording");
  if (tip_text.has_value() == pivot_recording.has_value()) {
    throw UsageError("axis needs exactly one of --tip X,Y,Z and --pivot-recording P.igs.mha");
  }

  Eigen::Vector3d tip_in_tool;
  std::string tip_source;
  if (tip_text) {
    tip_in_tool = ParseVector3("--tip", *tip_text);
    tip_source = "--tip";
  } else {
    const ToolPoses pivot_poses =
        ReadToolPoses(*pivot_recording, tool, a->Get("--reference"), std::nullopt);
    const ostnav::calibration::PivotResult pivot =
        ostnav::calibration::CalibratePivot(pivot_poses.tool_to_reference);
    if (!pivot.confident()) {
      throw RefusedInput(
          "axis: the pivot recording " + *pivot_recording +
          " gives a poor pivot, so no tip to sign the axis: " + pivot.quality_reason);
    }
    tip_in_tool = pivot.tip_in_tool_mm;
    tip_source = "pivot calibration of " + *pivot_recording;
  }

  const ToolPoses poses = ReadToolPoses(recording, tool, a->Get("--reference"), a->Get("--frames"));
  const ostnav::calibration::AxisResult r =
      ostnav::calibration::CalibrateAxis(poses.tool_to_reference);
  const Eigen::Vector3d axis =
      ostnav::calibration::ShaftTowardsMarkers(r.shaft_in_tool, tip_in_tool);
  const Eigen::Vector3d axis_in_reference = axis.dot(r.shaft_in_tool) >= 0
                                                ? r.shaft_in_reference
                                                : Eigen::Vector3d(-r.shaft_in_reference);
  const Rigid3 tip_to_tool = ostnav::calibration::TipToToolFromPivotAndAxis(tip_in_tool, axis);
  const std::string tip_frame = poses.tool_frame + "Tip";
  const std::string tip_to_tool_name = tip_frame + "To" + poses.tool_frame;

  if (a->Flag("--json")) {
    Json j;
    j["recording"] = recording;
    j["tool"] = tool;
    j["reference_frame"] = poses.reference_frame;
    j["frames"] = {poses.range.first, poses.range.last};
    j["axis"] = JsonVector(axis);
    j["axis_in_reference"] = JsonVector(axis_in_reference);
    // Under the issue's fixed key, whatever the tool is called; the full name beside it.
    j["StylusTipToStylus"] = JsonRowMajor(tip_to_tool);
    j["tip_to_tool_name"] = tip_to_tool_name;
    j["tip_offset_mm"] = JsonVector(tip_in_tool);
    j["tip_source"] = tip_source;
    j["wobble_rms_deg"] = r.wobble_rms_deg;
    j["spin_range_deg"] = r.spin_range_deg;
    j["usable"] = r.usable_count;
    j["skipped"] = r.skipped_count;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "axis calibration: " << tool << " in the " << poses.reference_frame
              << " frame, frames " << RangeText(poses) << " of " << recording << "\n";
    Row("axis (" + poses.tool_frame + " frame, tip to markers)", Text(axis, 5));
    Row("axis (" + poses.reference_frame + " frame)", Text(axis_in_reference, 5));
    Row("tip offset (mm, " + poses.tool_frame + " frame)",
        Text(tip_in_tool) + "  (" + tip_source + ")");
    RowMajorRows(tip_to_tool_name, tip_to_tool);
    Row("wobble RMS (deg)", Fixed(r.wobble_rms_deg));
    Row("spin range (deg)", Fixed(r.spin_range_deg, 1));
    Row("usable poses", std::to_string(r.usable_count));
    Row("skipped (not OK)", std::to_string(r.skipped_count));
  }
  return 0;
}

// ----------------------------------------------------------------------------------------------
// register-points

int RegisterPoints(const std::vector<std::string>& args) {
  ostnav::cli::OptionSet options;
  options.Required("--fixed", "F.csv", "points in the fixed frame (x,y,z or name,x,y,z rows)")
      .Required("--moving", "M.csv", "the same points in the moving frame")
      .Value("--targets", "T.csv", "targets (fixed frame) for the predicted TRE")
      .Value("--fle-mm", "E", "fiducial localisation error (default: estimated from FRE)")
      .Flag("--json", kJsonHelp);
  const auto a =
      ParseSubcommand("register-points --fixed F.csv --moving M.csv [options]", options, args);
  if (!a) return 0;
  const std::string fixed_path = a->Required("--fixed");
  const std::string moving_path = a->Required("--moving");
  const std::optional<double> fle_option = a->Number("--fle-mm");
  if (fle_option && *fle_option < 0) throw UsageError("--fle-mm must not be negative");
  const ostnav::registration::NamedPoints fixed = ostnav::registration::ReadPointCsv(fixed_path);
  const ostnav::registration::NamedPoints moving = ostnav::registration::ReadPointCsv(moving_path);
  std::optional<ostnav::registration::NamedPoints> targets;
  if (const auto path = a->Get("--targets")) targets = ostnav::registration::ReadPointCsv(*path);

  ostnav::registration::PointPairs pairs;
  std::string pairing;
  if (fixed.named() && moving.named()) {
    pairs = ostnav::registration::PairByName(moving, fixed);
    pairing = "by name";
  } else if (!fixed.named() && !moving.named()) {
    if (fixed.points.size() != moving.points.size()) {
      throw RefusedInput("register-points: " + fixed_path + " has " +
                         std::to_string(fixed.points.size()) + " points and " + moving_path +
                         " has " + std::to_string(moving.points.size()) +
                         "; unnamed points pair by order, so the counts must match");
    }
    pairs.moving = moving.points;
    pairs.fixed = fixed.points;
    pairs.names.assign(moving.points.size(), "");
    pairing = "by order";
  } else {
    throw RefusedInput("register-points: " + (fixed.named() ? fixed_path : moving_path) +
                       " names its points but " + (fixed.named() ? moving_path : fixed_path) +
                       " does not; give names in both files (paired by name) or in neither "
                       "(paired by order)");
  }

  const ostnav::registration::PairedPointResult r =
      ostnav::registration::RegisterPairedPoints(pairs.moving, pairs.fixed);
  const int n = static_cast<int>(pairs.fixed.size());
  const double fle_mm =
      fle_option ? *fle_option : ostnav::registration::EstimateFleFromFre(n, r.fre_mm);
  const std::string fle_source = fle_option ? "--fle-mm" : "estimated from FRE";
  std::vector<double> tre_mm;
  if (targets) {
    for (const Eigen::Vector3d& target : targets->points) {
      tre_mm.push_back(ostnav::registration::PredictTreRms(pairs.fixed, fle_mm, target));
    }
  }

  if (a->Flag("--json")) {
    Json j;
    j["MovingToFixed"] = JsonRowMajor(r.moving_to_fixed);
    j["fre_mm"] = r.fre_mm;
    j["residuals_mm"] = JsonNumbers(r.residuals_mm);
    j["leave_one_out_mm"] = JsonNumbers(r.leave_one_out_mm);
    j["names"] = pairs.names;
    j["pairing"] = pairing;
    j["fle_mm"] = fle_mm;
    j["fle_source"] = fle_source;
    j["tre_predicted_mm"] = JsonNumbers(tre_mm);
    if (targets) j["target_names"] = targets->names;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "paired-point registration: " << moving_path << " onto " << fixed_path << ", " << n
              << " pairs " << pairing << "\n";
    RowMajorRows("MovingToFixed", r.moving_to_fixed);
    Row("FRE (RMS, mm)", Fixed(r.fre_mm));
    std::cout << "  " << std::left << std::setw(12) << "point" << std::right << std::setw(14)
              << "residual mm" << std::setw(18) << "leave-one-out mm"
              << "\n";
    for (int i = 0; i < n; ++i) {
      const std::string name = pairs.names[i].empty() ? "#" + std::to_string(i) : pairs.names[i];
      const std::string loo =
          r.leave_one_out_mm.empty() ? std::string("-") : Fixed(r.leave_one_out_mm[i]);
      std::cout << "  " << std::left << std::setw(12) << name << std::right << std::setw(14)
                << Fixed(r.residuals_mm[i]) << std::setw(18) << loo << "\n";
    }
    Row("FLE (mm)", Fixed(fle_mm) + " (" + fle_source + ")");
    if (targets) {
      std::cout << "  " << std::left << std::setw(12) << "target" << std::right << std::setw(24)
                << "predicted TRE RMS mm"
                << "\n";
      for (std::size_t t = 0; t < tre_mm.size(); ++t) {
        const std::string name = targets->named() ? targets->names[t] : "#" + std::to_string(t);
        std::cout << "  " << std::left << std::setw(12) << name << std::right << std::setw(24)
                  << Fixed(tre_mm[t]) << "\n";
      }
    }
  }
  return 0;
}

// ----------------------------------------------------------------------------------------------
// register-surface

Rigid3 ReadInitialPose(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw std::runtime_error(path + ": cannot be read");
  std::stringstream text;
  text << file.rdbuf();
  try {
    return ostnav::FromMatrix(ostnav::ParseRowMajor(text.str()));
  } catch (const ostnav::GeometryError& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

int RegisterSurface(const std::vector<std::string>& args) {
  ostnav::cli::OptionSet options;
  options.Required("--points", "P.csv", "the collected points")
      .Required("--surface", "S.stl", "the mesh (.stl .obj .ply .vtp .vtk)")
      .Value("--initial", "T.txt", "16 row-major numbers (default: identity)")
      .Flag("--json", kJsonHelp);
  const auto a =
      ParseSubcommand("register-surface --points P.csv --surface S.stl [options]", options, args);
  if (!a) return 0;
  const std::string points_path = a->Required("--points");
  const std::string surface_path = a->Required("--surface");
  const Rigid3 initial =
      a->Get("--initial") ? ReadInitialPose(*a->Get("--initial")) : Rigid3::Identity();
  const ostnav::registration::NamedPoints points = ostnav::registration::ReadPointCsv(points_path);
  const ostnav::registration::TriangleMesh mesh =
      ostnav::registration::LoadTriangleMesh(surface_path);
  const ostnav::registration::ClosestPointTree tree(mesh);
  const ostnav::registration::IcpResult r =
      ostnav::registration::RegisterPointsToSurface(points.points, tree, initial);

  const Summary distances = Summarize(r.distances_mm);
  if (a->Flag("--json")) {
    Json j;
    j["PointsToSurface"] = JsonRowMajor(r.points_to_surface);
    j["rms_mm"] = r.rms_mm;
    j["iterations"] = r.iterations;
    j["converged"] = r.converged;
    j["stop"] = ostnav::registration::ToString(r.stop);
    j["message"] = r.message;
    j["inliers"] = r.inlier_count;
    j["points"] = points.points.size();
    j["distances_mm"] = JsonNumbers(r.distances_mm);
    j["distance_median_mm"] = distances.median;
    j["distance_p95_mm"] = distances.p95;
    j["distance_max_mm"] = distances.max;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "surface registration: " << points.points.size() << " points of " << points_path
              << " onto " << surface_path << " (" << mesh.triangles.size() << " triangles)\n";
    RowMajorRows("PointsToSurface", r.points_to_surface);
    Row("RMS over inliers (mm)", Fixed(r.rms_mm));
    Row("inliers", std::to_string(r.inlier_count) + " of " + std::to_string(points.points.size()));
    Row("distances median / 95% / max (mm)",
        Fixed(distances.median) + " / " + Fixed(distances.p95) + " / " + Fixed(distances.max));
    Row("iterations",
        std::to_string(r.iterations) + " (" + std::to_string(r.coarse_iterations) + " coarse)");
    Row("converged", std::string(r.converged ? "yes" : "NO") + ": " + r.message);
  }
  if (!r.converged) {
    throw UntrustedResult("register-surface: ICP DID NOT CONVERGE, do not use this transform: " +
                          r.message);
  }
  return 0;
}

// ----------------------------------------------------------------------------------------------
// camera, rig, hand-eye: calibrations of the AprilTag cameras

// "a,b,c" -> {"a", "b", "c"}.
std::vector<std::string> SplitList(const std::string& option, const std::string& text) {
  const std::vector<std::string> parts = ostnav::Split(text, ',');
  for (const std::string& part : parts)
    if (part.empty()) throw UsageError(option + " " + text + ": an empty item in the list");
  return parts;
}

Json JsonPose(const Rigid3& transform) {
  Json j;
  j["matrix"] = JsonRowMajor(transform);
  const ostnav::NdiPose ndi = ostnav::ToNdi(transform);
  j["quaternion_wxyz"] = {ndi[0], ndi[1], ndi[2], ndi[3]};
  j["translation_mm"] = {ndi[4], ndi[5], ndi[6]};
  return j;
}

// The previous version's path, or "none".
std::string KeptText(const std::optional<std::filesystem::path>& kept) {
  return kept ? kept->string() : std::string("none (new file)");
}

int Camera(const std::vector<std::string>& args) {
  namespace cal = ostnav::calibration;
  ostnav::cli::OptionSet declared;
  declared.Required("--images", "DIR", "the folder of images")
      .Required("--board", "BOARD", "chessboard:..., charuco:... or aprilgrid:...")
      .Required("--out", "FILE.json", "the intrinsics (the previous version kept as FILE.json.N)")
      .Value("--min-views", "N", "views needed (default 10)")
      .Flag("--fix-k3", "keep k3 at 0")
      .Flag("--json", kJsonHelp);
  const auto a = ParseSubcommand("camera --images DIR --board BOARD --out FILE.json [options]",
                                 declared, args);
  if (!a) return 0;
  const std::string folder = a->Required("--images");
  const std::string out = a->Required("--out");
  cal::BoardSpec board;
  try {
    board = cal::ParseBoardSpec(a->Required("--board"));
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  cal::CameraCalibrationOptions options;
  options.fix_k3 = a->Flag("--fix-k3");
  if (const auto n = a->Integer("--min-views", 3, 1000000))
    options.min_views = static_cast<int>(*n);

  const std::vector<std::filesystem::path> files = cal::ImageFilesIn(folder);
  if (files.empty()) throw RefusedInput("camera: " + folder + " holds no image files");
  const std::vector<Eigen::Vector3d> points = cal::BoardPoints(board);
  std::vector<cal::CameraCalibrationView> views;
  std::vector<std::pair<std::string, std::string>> rejected;  // image, reason
  int width = 0, height = 0;
  for (const std::filesystem::path& file : files) {
    const std::string name = file.filename().string();
    cal::GrayImage image;
    try {
      image = cal::ReadGrayImage(file);
    } catch (const std::runtime_error&) {
      rejected.emplace_back(name, "cannot be read as an image");
      continue;
    }
    if (width == 0) {
      width = image.width;
      height = image.height;
    }
    if (image.width != width || image.height != height) {
      rejected.emplace_back(name, "is " + std::to_string(image.width) + "x" +
                                      std::to_string(image.height) + ", the first image " +
                                      std::to_string(width) + "x" + std::to_string(height));
      continue;
    }
    const cal::BoardObservation found = cal::DetectBoard(board, image);
    if (!found.found) {
      rejected.emplace_back(name, "board not found: " + found.reason);
      continue;
    }
    cal::CameraCalibrationView view;
    view.name = name;
    for (std::size_t i = 0; i < found.point_ids.size(); ++i) {
      view.board_points.push_back(points[found.point_ids[i]]);
      view.pixels.push_back(found.pixels[i]);
    }
    views.push_back(std::move(view));
  }
  for (const auto& [name, reason] : rejected)
    std::cerr << "ostnav-calibrate: camera: rejected " << name << ": " << reason << "\n";
  if (width == 0) throw RefusedInput("camera: no image of " + folder + " can be read");

  const cal::CameraCalibrationResult r = cal::CalibrateCamera(views, width, height, options);
  const std::optional<std::filesystem::path> kept = cal::SaveIntrinsics(out, r);
  if (a->Flag("--json")) {
    Json j;
    j["images"] = folder;
    j["board"] = cal::ToString(board);
    j["fx"] = r.camera.fx;
    j["fy"] = r.camera.fy;
    j["cx"] = r.camera.cx;
    j["cy"] = r.camera.cy;
    j["distortion"] = r.camera.distortion;
    j["rms_px"] = r.rms_px;
    j["per_image_px"] = r.per_image_px;
    j["principal_point_sd_px"] = {r.principal_point_sd_px.x(), r.principal_point_sd_px.y()};
    j["used_images"] = r.view_names;
    j["width"] = width;
    j["height"] = height;
    Json rejections = Json::array();
    for (const auto& [name, reason] : rejected)
      rejections.push_back({{"image", name}, {"reason", reason}});
    j["rejected"] = rejections;
    j["tilt_spread_deg"] = r.tilt_spread_deg;
    j["saved"] = out;
    j["previous_kept_as"] = kept ? Json(kept->string()) : Json(nullptr);
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "camera calibration: " << views.size() << " of " << files.size() << " images of "
              << folder << " with the board " << cal::ToString(board) << "\n";
    Row("image size (px)", std::to_string(width) + " x " + std::to_string(height));
    Row("fx, fy (px)", Fixed(r.camera.fx) + "  " + Fixed(r.camera.fy));
    Row("cx, cy (px)", Fixed(r.camera.cx) + "  " + Fixed(r.camera.cy));
    Row("cx, cy standard errors (px)",
        Fixed(r.principal_point_sd_px.x()) + "  " + Fixed(r.principal_point_sd_px.y()));
    std::string distortion;
    for (double k : r.camera.distortion) {
      distortion += distortion.empty() ? "" : "  ";
      distortion += Fixed(k, 6);
    }
    Row("distortion (k1 k2 p1 p2 k3)", distortion);
    Row("RMS reprojection error (px)", Fixed(r.rms_px));
    for (std::size_t v = 0; v < r.view_names.size(); ++v)
      Row("  " + r.view_names[v] + " (px)", Fixed(r.per_image_px[v]));
    Row("tilt spread (deg)", Fixed(r.tilt_spread_deg, 1));
    for (const auto& [name, reason] : rejected) Row("rejected " + name, reason);
    Row("saved", out + " (previous: " + KeptText(kept) + ")");
  }
  return 0;
}

int Rig(const std::vector<std::string>& args) {
  namespace cal = ostnav::calibration;
  ostnav::cli::OptionSet options;
  options.Required("--images", "DIR_A,DIR_B[,...]", "a folder of images per camera")
      .Required("--intrinsics", "A.json,B.json[,...]", "each camera's intrinsics")
      .Required("--layout", "L.json", "the tag body's layout")
      .Required("--out", "RIG.json", "the static transforms CamToRig")
      .Value("--cameras", "CamA,CamB,...", "the cameras' names (default CamA, CamB, ...)")
      .Value("--rig-frame", "Rig", "the rig frame's name (default Rig)")
      .Flag("--json", kJsonHelp);
  const auto a = ParseSubcommand(
      "rig --images DIR_A,DIR_B --intrinsics A.json,B.json --layout L.json --out RIG.json "
      "[options]",
      options, args);
  if (!a) return 0;
  const std::vector<std::string> folders = SplitList("--images", a->Required("--images"));
  const std::vector<std::string> intrinsic_files =
      SplitList("--intrinsics", a->Required("--intrinsics"));
  if (folders.size() != intrinsic_files.size())
    throw UsageError("--images names " + std::to_string(folders.size()) +
                     " folders but --intrinsics " + std::to_string(intrinsic_files.size()) +
                     " files");
  if (folders.size() < 2) throw UsageError("rig needs the images of at least two cameras");
  std::vector<std::string> names;
  if (const auto text = a->Get("--cameras")) {
    names = SplitList("--cameras", *text);
    if (names.size() != folders.size())
      throw UsageError("--cameras names " + std::to_string(names.size()) + " cameras, --images " +
                       std::to_string(folders.size()));
  } else {
    for (std::size_t c = 0; c < folders.size(); ++c)
      names.push_back(std::string("Cam") + static_cast<char>('A' + c));
  }
  const std::string rig_frame = a->Get("--rig-frame").value_or("Rig");
  const std::string out = a->Required("--out");
  std::vector<ostnav::TransformName> camera_to_rig_names;
  for (const std::string& name : names) {
    try {
      camera_to_rig_names.emplace_back(name, rig_frame);
    } catch (const ostnav::TransformNameError& e) {
      throw UsageError("--cameras / --rig-frame: " + std::string(e.what()));
    }
  }
  const ostnav::TagLayout layout = ostnav::LoadTagLayout(a->Required("--layout"));
  std::vector<cal::PinholeCamera> cameras;
  for (const std::string& file : intrinsic_files) cameras.push_back(cal::LoadIntrinsics(file));

  // Frames are synchronised by file name: the same name in every folder is the same instant.
  std::map<std::string, int> frame_of_name;
  std::vector<std::vector<std::filesystem::path>> files;
  for (const std::string& folder : folders) {
    files.push_back(cal::ImageFilesIn(folder));
    for (const std::filesystem::path& file : files.back())
      frame_of_name.emplace(file.filename().string(), 0);
  }
  int next = 0;
  for (auto& [name, frame] : frame_of_name) frame = next++;
  std::vector<cal::RigTagObservation> observations;
  std::vector<int> images_with_tags(folders.size(), 0);
  for (std::size_t c = 0; c < folders.size(); ++c) {
    for (const std::filesystem::path& file : files[c]) {
      const cal::GrayImage image = cal::ReadGrayImage(file);
      bool any = false;
      for (const cal::DetectedTag& tag : cal::DetectTagCorners(image.pixels.data(), image.width,
                                                               image.height, layout.family, 2.0)) {
        if (layout.Find(tag.id) == nullptr) continue;
        observations.push_back({static_cast<int>(c), frame_of_name.at(file.filename().string()),
                                tag.id, tag.corners_px});
        any = true;
      }
      images_with_tags[c] += any ? 1 : 0;
    }
  }
  const cal::RigCalibrationResult r = cal::CalibrateRig(cameras, layout, observations);

  ostnav::TransformRepository repository;
  for (std::size_t c = 0; c < cameras.size(); ++c)
    repository.SetStatic(camera_to_rig_names[c].ToString(), r.cameras[c].camera_to_rig);
  repository.SaveStatic(out, "ostnav-calibrate rig: " + std::to_string(frame_of_name.size()) +
                                 " frames of " + layout.body + ", rig frame = " + names[0]);
  if (a->Flag("--json")) {
    Json j;
    j["layout_body"] = layout.body;
    j["frames"] = frame_of_name.size();
    j["rms_px"] = r.rms_px;
    j["converged"] = r.converged;
    Json list = Json::array();
    for (std::size_t c = 0; c < cameras.size(); ++c) {
      Json camera;
      camera["name"] = camera_to_rig_names[c].ToString();
      camera["images"] = folders[c];
      camera["images_with_tags"] = images_with_tags[c];
      camera["CameraToRig"] = JsonPose(r.cameras[c].camera_to_rig);
      camera["pnp_average_CameraToRig"] = JsonPose(r.cameras[c].initial_camera_to_rig);
      camera["rms_px"] = r.cameras[c].rms_px;
      camera["corners"] = r.cameras[c].corners;
      camera["outliers"] = r.cameras[c].outliers;
      list.push_back(camera);
    }
    j["cameras"] = list;
    j["saved"] = out;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "rig calibration: " << cameras.size() << " cameras, " << frame_of_name.size()
              << " frames of " << layout.body << " (rig frame " << rig_frame << " = " << names[0]
              << ")\n";
    for (std::size_t c = 0; c < cameras.size(); ++c) {
      RowMajorRows(camera_to_rig_names[c].ToString(), r.cameras[c].camera_to_rig);
      Row("  reprojection RMS (px)", Fixed(r.cameras[c].rms_px));
      Row("  outlier corners",
          std::to_string(r.cameras[c].outliers) + " of " + std::to_string(r.cameras[c].corners));
      Row("  images with tags",
          std::to_string(images_with_tags[c]) + " of " + std::to_string(files[c].size()));
    }
    Row("RMS over every camera (px)", Fixed(r.rms_px));
    Row("solver", r.solver_report);
    Row("saved", out + " (previous versions kept as .N)");
  }
  if (!r.converged)
    throw UntrustedResult("rig: the bundle adjustment did not converge: " + r.solver_report);
  return 0;
}

int HandEye(const std::vector<std::string>& args) {
  namespace cal = ostnav::calibration;
  ostnav::cli::OptionSet options;
  options.Required("--recording", "F.igs.mha", "the tracking recording")
      .Required("--tracker", "ReferenceToTracker", "the marker body's transform")
      .Required("--camera", "ReferenceTagsToCamA", "the tag body's transform")
      .Value("--out", "CamAToTracker.json", "where to save (default: named after the result)")
      .Flag("--json", kJsonHelp);
  const auto a = ParseSubcommand(
      "hand-eye --recording F.igs.mha --tracker ReferenceToTracker --camera ReferenceTagsToCamA "
      "[options]",
      options, args);
  if (!a) return 0;
  const std::string recording = a->Required("--recording");
  const std::string tracker = a->Required("--tracker");
  const std::string camera = a->Required("--camera");
  ostnav::TransformName tracker_name("A", "B"), camera_name("A", "B");
  try {
    tracker_name = ostnav::TransformName::Parse(tracker);
    camera_name = ostnav::TransformName::Parse(camera);
  } catch (const ostnav::TransformNameError& e) {
    throw UsageError("--tracker / --camera: " + std::string(e.what()));
  }
  // MarkersToTracker_i * TagsToMarkers = CameraToTracker * TagsToCamera_i.
  const ostnav::TransformName camera_to_tracker_name(camera_name.to(), tracker_name.to());
  const ostnav::TransformName tags_to_markers_name(camera_name.from(), tracker_name.from());
  const std::string out = a->Get("--out").value_or(camera_to_tracker_name.ToString() + ".json");

  const ostnav::Sequence sequence = ostnav::ReadSequenceFile(recording);
  std::vector<cal::HandEyePose> poses;
  std::vector<std::size_t> frame_of_pose;
  bool tracker_seen = false, camera_seen = false;
  for (std::size_t f = 0; f < sequence.frames.size(); ++f) {
    tracker_seen = tracker_seen || sequence.frames[f].FindTransform(tracker) != nullptr;
    camera_seen = camera_seen || sequence.frames[f].FindTransform(camera) != nullptr;
    const std::optional<Rigid3> markers_to_tracker = sequence.OkTransform(f, tracker);
    const std::optional<Rigid3> tags_to_camera = sequence.OkTransform(f, camera);
    if (!markers_to_tracker || !tags_to_camera) continue;
    poses.push_back({*markers_to_tracker, *tags_to_camera});
    frame_of_pose.push_back(f);
  }
  if (!tracker_seen || !camera_seen)
    throw std::runtime_error(recording + ": no frame has a transform " +
                             (tracker_seen ? camera : tracker));
  const cal::HandEyeResult r = cal::CalibrateHandEye(poses);

  ostnav::TransformRepository repository;
  repository.SetStatic(camera_to_tracker_name.ToString(), r.camera_to_tracker);
  repository.SetStatic(tags_to_markers_name.ToString(), r.tags_to_markers);
  repository.SaveStatic(
      out, "ostnav-calibrate hand-eye: " + std::to_string(poses.size()) + " poses of " + recording);
  const Summary rotation = Summarize(r.rotation_residual_deg);
  const Summary translation = Summarize(r.translation_residual_mm);
  if (a->Flag("--json")) {
    Json j;
    j["recording"] = recording;
    j["poses"] = poses.size();
    j["skipped"] = sequence.frames.size() - poses.size();
    j[camera_to_tracker_name.ToString()] = JsonPose(r.camera_to_tracker);
    j[tags_to_markers_name.ToString()] = JsonPose(r.tags_to_markers);
    j["closed_form_" + camera_to_tracker_name.ToString()] =
        JsonPose(r.closed_form_camera_to_tracker);
    j["rotation_residual_deg"] = r.rotation_residual_deg;
    j["translation_residual_mm"] = r.translation_residual_mm;
    j["rotation_rms_deg"] = r.rotation_rms_deg;
    j["translation_rms_mm"] = r.translation_rms_mm;
    Json outliers = Json::array();
    for (std::size_t i = 0; i < poses.size(); ++i)
      if (r.outlier[i]) outliers.push_back(frame_of_pose[i]);
    j["outlier_frames"] = outliers;
    j["rotation_range_deg"] = r.rotation_range_deg;
    j["axis_spread_deg"] = r.axis_spread_deg;
    j["saved"] = out;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "hand-eye calibration: " << tracker << " and " << camera << ", " << poses.size()
              << " of " << sequence.frames.size() << " frames of " << recording << "\n";
    RowMajorRows(camera_to_tracker_name.ToString(), r.camera_to_tracker);
    RowMajorRows(tags_to_markers_name.ToString(), r.tags_to_markers);
    Row("residual RMS over inliers",
        Fixed(r.translation_rms_mm) + " mm  " + Fixed(r.rotation_rms_deg) + " deg");
    Row("residuals median / 95% / max (mm)", Fixed(translation.median) + " / " +
                                                 Fixed(translation.p95) + " / " +
                                                 Fixed(translation.max));
    Row("residuals median / 95% / max (deg)",
        Fixed(rotation.median) + " / " + Fixed(rotation.p95) + " / " + Fixed(rotation.max));
    Row("outlier poses", std::to_string(r.outlier_count));
    Row("rotation range / axis spread (deg)",
        Fixed(r.rotation_range_deg, 1) + " / " + Fixed(r.axis_spread_deg, 1));
    Row("saved", out + " (previous versions kept as .N)");
  }
  return 0;
}

#ifdef OSTNAV_HMD_WIZARD
// The SPAAM wizard lives in tools/wizards/hmd_wizard.h; this only maps its errors to ours.
int Hmd(const std::vector<std::string>& args) {
  if (args.size() == 1 && (args[0] == "--help" || args[0] == "-h")) {
    std::cout << "usage:\n" << ostnav::tools::kHmdWizardUsage;
    return 0;
  }
  try {
    ostnav::tools::RunHmdWizard(ostnav::tools::ParseHmdWizardArguments(args), std::cout);
  } catch (const ostnav::tools::HmdWizardUsageError& e) {
    throw UsageError(e.what());
  }
  return 0;
}
#endif

#ifdef OSTNAV_LIVE_WIZARDS
// The live wizards (tools/wizards/live_wizards.h) print their own errors and exit codes.
int Live(const std::vector<std::string>& args) {
  if (args.size() == 1 && (args[0] == "--help" || args[0] == "-h")) {
    std::cout << "usage:\n" << ostnav::wizards::kLiveUsage;
    return 0;
  }
  return ostnav::wizards::RunLiveWizard(args, std::cin, std::cout, std::cerr);
}
#endif

int Run(const std::string& command, const std::vector<std::string>& args) {
  static const std::map<std::string, std::function<int(const std::vector<std::string>&)>> commands =
      {{"pivot", Pivot},
#ifdef OSTNAV_LIVE_WIZARDS
       {"live", Live},
#endif
#ifdef OSTNAV_HMD_WIZARD
       {"hmd", Hmd},
#endif
       {"axis", Axis},
       {"register-points", RegisterPoints},
       {"register-surface", RegisterSurface},
       {"camera", Camera},
       {"rig", Rig},
       {"hand-eye", HandEye}};
  const auto it = commands.find(command);
  if (it == commands.end()) throw UsageError("unknown subcommand '" + command + "'");
  return it->second(args);
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + std::min(argc, 2), argv + argc);
  const std::string command = argc >= 2 ? argv[1] : "";
  if (command == "--help" || command == "-h") {
    std::cout << kUsage;
    return 0;
  }
  try {
    if (command.empty()) throw UsageError("needs a subcommand");
    return Run(command, args);
  } catch (const UsageError& e) {
    std::cerr << "ostnav-calibrate: " << e.what() << "\n" << kUsage;
    return 1;
  } catch (const UntrustedResult& e) {
    std::cerr << "ostnav-calibrate: warning: " << e.what() << "\n";
    return 2;
  } catch (const RefusedInput& e) {
    std::cerr << "ostnav-calibrate: refused: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ostnav-calibrate: error: " << e.what() << "\n";
    return 1;
  }
}
