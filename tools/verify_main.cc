// ostnav-verify: the accuracy-block verification of seed system S1 (issue 9).
//
//   ostnav-verify --simulate [--noise-mm 0.25] [--seed N] --out DIR [--json]
//                 [--max-mean-distance-mm 0.5] [--max-mean-angle-deg 0.6]
//                 [--inject-tip-error-mm E]
//
// --simulate runs the S1 protocol in the virtual operating room: the accuracy block
// (preop/accuracy_block.h, design seed 1) with a patient reference mounted beside it, in front
// of a simulated Polaris Vicra that sees every marker of the stylus (NDI 8700340 geometry) and
// of the reference (8700339) with Gaussian noise and refits each tool (sim/marker_measurement.h),
// 20 frames a second. The scripted technician (sim/motion.h): pivots the probe in a divot
// (20 s) and spins it about its shaft (10 s); holds its tip for 1 s in each of 6 fiducial holes;
// touches 300 points on the block's plateaus and side walls; holds its tip for 1 s in each of
// 100 target holes (the shaft tilted up to 20 degrees, turned any way about itself) and the
// probe for 1 s in each of 30 through holes. verify/s1_evaluation.h then calibrates, registers
// and measures exactly as a live session does, and the run is repeated with the truth in place
// of each stage's estimate to show where the error comes from: tracker noise only, + the probe's
// calibrations, + the registration (the full run).
//
// --inject-tip-error-mm E breaks the pivot stage on purpose: the calibrated tip is moved by E mm
// sideways (along the stylus's x axis), which the verification must catch.
//
// Output: the per-region table (or with --json the summary: mean_distance_mm, sd_distance_mm,
// max_distance_mm, mean_angle_deg, sd_angle_deg, max_angle_deg, regions, plus stages,
// acceptance, calibration, registration and report), and DIR/holes.csv, summary.json,
// report.html. Progress goes to stderr. Everything follows from --seed.
// Exit codes: 0 the verification passed its acceptance limits; 2 refused input (a wrong command
// line, data a calibration refuses) or a verification that failed its limits; 1 other errors.
#include "core/pose_status.h"
#include "core/refused_input.h"
#include "core/rigid_transform.h"
#include "preop/accuracy_block.h"
#include "registration/closest_point.h"
#include "sim/marker_measurement.h"
#include "sim/motion.h"
#include "sim/tracker_model.h"
#include "verify/accuracy_report.h"
#include "verify/s1_evaluation.h"
#include "verify/s1_plan.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <iostream>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using ostnav::Rigid3;
namespace verify = ostnav::verify;
namespace sim = ostnav::sim;

constexpr const char* kUsage = R"(usage:
  ostnav-verify --simulate [--noise-mm 0.25] [--seed N] --out DIR [--json]
                [--max-mean-distance-mm 0.5] [--max-mean-angle-deg 0.6]
                [--inject-tip-error-mm E]
      --simulate   run the S1 accuracy-block protocol in the virtual operating room
      --noise-mm   3D RMS noise of each marker of the simulated Vicra (default 0.25)
      --seed       seed of the noise and of the scripted technician (default 1)
      --out        folder for holes.csv, summary.json and report.html
      --json       print the summary as JSON instead of the table
      --max-mean-distance-mm, --max-mean-angle-deg   acceptance limits (default 0.5, 0.6)
      --inject-tip-error-mm  move the calibrated tip sideways by E mm (a broken stage)
exit codes: 0 passed, 2 refused input or failed the acceptance limits, 1 other errors
)";

constexpr double kPi = 3.14159265358979323846;
constexpr double kFrameRateHz = 20;  // a Vicra
constexpr std::uint32_t kBlockSeed = 1;
constexpr double kMeshVoxelMm = 1.0;  // fine enough on the flat faces the points touch
constexpr int kSurfacePoints = 300;
constexpr int kDwellFrames = 20;  // 1 s held still in a hole

// Marker positions (mm, tool frame) of NDI's passive stylus 8700340 and reference 8700339, and
// the simulated probe: its tip is off the marker axis, and its shaft (through the tip, towards
// the markers) is not exactly the tip-to-origin line, as on a real tool.
const std::vector<Eigen::Vector3d> kStylusMarkers = {
    {0, 0, 0}, {0, 0, 50}, {0, 25, 100}, {0, -25, 135}};
const std::vector<Eigen::Vector3d> kReferenceMarkers = {
    {0, 0, 0}, {0, 28.59, 41.02}, {0, 0, 88}, {0, -44.32, 40.45}};
const Eigen::Vector3d kTipInStylus(12.5, -4.0, -158.0);
const Eigen::Vector3d kShaftInStylus = Eigen::Vector3d(-4.5, 12.0, 158.0).normalized();

struct Options {
  bool simulate = false;
  double noise_mm = 0.25;
  std::uint64_t seed = 1;
  std::string out;
  bool json = false;
  double max_mean_distance_mm = 0.5;
  double max_mean_angle_deg = 0.6;
  double inject_tip_error_mm = 0;
};

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

template <typename... Parts>
std::string Join(const Parts&... parts) {
  std::string text;
  ((text += parts), ...);
  return text;
}

std::string Fixed(double value, int digits = 3) {
  std::ostringstream text;
  text.setf(std::ios::fixed);
  text.precision(digits);
  text << value;
  return text.str();
}

double ParseNumber(const std::string& option, const std::string& text) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(value)) {
    throw UsageError(Join(option, " needs a number, got '", text, "'"));
  }
  return value;
}

Options ParseArguments(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string option = argv[i];
    if (option == "--simulate") {
      o.simulate = true;
      continue;
    }
    if (option == "--json") {
      o.json = true;
      continue;
    }
    if (i + 1 >= argc) throw UsageError(Join(option, " needs a value"));
    const std::string value = argv[++i];
    if (option == "--out") {
      o.out = value;
    } else if (option == "--noise-mm") {
      o.noise_mm = ParseNumber(option, value);
      if (o.noise_mm < 0 || o.noise_mm > 2) throw UsageError("--noise-mm must be from 0 to 2");
    } else if (option == "--seed") {
      const double seed = ParseNumber(option, value);
      if (seed < 0 || seed != std::floor(seed) || seed > 4e9) {
        throw UsageError("--seed must be a whole number from 0 to 4000000000");
      }
      o.seed = static_cast<std::uint64_t>(seed);
    } else if (option == "--max-mean-distance-mm") {
      o.max_mean_distance_mm = ParseNumber(option, value);
      if (o.max_mean_distance_mm <= 0) throw UsageError(Join(option, " must be positive"));
    } else if (option == "--max-mean-angle-deg") {
      o.max_mean_angle_deg = ParseNumber(option, value);
      if (o.max_mean_angle_deg <= 0) throw UsageError(Join(option, " must be positive"));
    } else if (option == "--inject-tip-error-mm") {
      o.inject_tip_error_mm = ParseNumber(option, value);
      if (std::abs(o.inject_tip_error_mm) > 20) {
        throw UsageError("--inject-tip-error-mm must be from -20 to 20");
      }
    } else {
      throw UsageError(Join("unknown option ", option));
    }
  }
  if (!o.simulate) {
    throw UsageError("only --simulate is available so far (live sessions are to come)");
  }
  if (o.out.empty()) throw UsageError("--out DIR is required");
  return o;
}

// The virtual operating room: the block in front of the Vicra, its top turned towards the
// sensor, and the patient reference on a post beside it.
struct Room {
  Rigid3 block_to_tracker;
  Rigid3 reference_to_tracker;
  sim::TrackerModel tracker = sim::VicraModel();
};

Room MakeRoom(double noise_mm) {
  Room room;
  const Eigen::Vector3d block_centre(90, 75, 16);
  const Eigen::Matrix3d turn = (Eigen::AngleAxisd(0.17, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(-0.44, Eigen::Vector3d::UnitX()))
                                   .matrix();
  room.block_to_tracker = Rigid3::Identity();
  room.block_to_tracker.linear() = turn;
  room.block_to_tracker.translation() = Eigen::Vector3d(20, -30, -950) - turn * block_centre;
  // The reference's markers (its y-z plane) face the sensor: its x axis along the block's z.
  Rigid3 reference_to_block = Rigid3::Identity();
  reference_to_block.linear() = Eigen::AngleAxisd(-kPi / 2, Eigen::Vector3d::UnitY()).matrix();
  reference_to_block.translation() = Eigen::Vector3d(280, 75, 40);
  room.reference_to_tracker = room.block_to_tracker * reference_to_block;
  room.tracker.marker_noise_rms_mm = noise_mm;
  return room;
}

// The stylus with its tip at `tip_in_tracker` and its shaft (tip towards the markers) along
// `shaft_in_tracker`, turned by `roll_rad` about the shaft.
Rigid3 StylusWithTipAt(const Eigen::Vector3d& tip_in_tracker,
                       const Eigen::Vector3d& shaft_in_tracker, double roll_rad) {
  const Eigen::Vector3d shaft = shaft_in_tracker.normalized();
  Rigid3 pose = Rigid3::Identity();
  pose.linear() = Eigen::AngleAxisd(roll_rad, shaft).matrix() *
                  Eigen::Quaterniond::FromTwoVectors(kShaftInStylus, shaft).matrix();
  pose.translation() = tip_in_tracker - pose.linear() * kTipInStylus;
  return pose;
}

// Records what the simulated Vicra reports while the stylus follows `motion` for `frames`
// frames and the reference stays where it is.
class SimulatedTracker {
 public:
  SimulatedTracker(const Room& room, std::uint64_t seed) : room_(room), random_(seed) {}

  verify::Capture Record(const sim::Motion& motion, int frames) {
    verify::Capture capture;
    for (int n = 0; n < frames; ++n) {
      const double t = n / kFrameRateHz;
      verify::TrackedFrame frame;
      frame.stylus_to_tracker = Measure(kStylusMarkers, motion.ToolToTracker(t));
      frame.reference_to_tracker = Measure(kReferenceMarkers, room_.reference_to_tracker);
      capture.push_back(frame);
      clock_s_ += 1 / kFrameRateHz;
    }
    return capture;
  }

  std::mt19937_64& random() { return random_; }

 private:
  ostnav::TimedPose Measure(const std::vector<Eigen::Vector3d>& markers,
                            const Rigid3& tool_to_tracker) {
    const sim::MarkerMeasurement m =
        sim::MeasureTool(markers, tool_to_tracker, room_.tracker.marker_noise_rms_mm, random_);
    ostnav::TimedPose pose;
    pose.transform = m.measured_tool_to_tracker;
    pose.timestamp_s = clock_s_;
    switch (sim::ClassifyMarkers(room_.tracker.volume, m.markers_in_tracker, 3)) {
      case sim::VolumeState::kInside:
        pose.status = ostnav::PoseStatus::kOk;
        break;
      case sim::VolumeState::kPartiallyOutside:
        pose.status = ostnav::PoseStatus::kPartiallyOutOfVolume;
        break;
      case sim::VolumeState::kOutside:
        pose.status = ostnav::PoseStatus::kOutOfVolume;
        break;
    }
    return pose;
  }

  const Room& room_;
  std::mt19937_64 random_;
  double clock_s_ = 0;
};

// The scripted technician: every step of the plan, as verify::S1Recording wants it.
verify::S1Recording SimulateSession(const Room& room, const ostnav::preop::AccuracyBlock& block,
                                    const verify::S1Plan& plan, std::uint64_t seed) {
  SimulatedTracker tracker(room, seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto uniform = [&](double low, double high) {
    return low + (high - low) * unit(tracker.random());
  };
  const Eigen::Matrix3d block_rotation = room.block_to_tracker.linear();
  const Eigen::Vector3d block_up = block_rotation * Eigen::Vector3d::UnitZ();
  // Shaft up out of the block, tilted by up to `tilt_deg` in any direction.
  const auto tilted_up = [&](double tilt_deg) -> Eigen::Vector3d {
    const double tilt = uniform(0, tilt_deg) * kPi / 180, azimuth = uniform(0, 2 * kPi);
    return block_rotation * Eigen::Vector3d(std::sin(tilt) * std::cos(azimuth),
                                            std::sin(tilt) * std::sin(azimuth), std::cos(tilt));
  };
  const auto roll = [&] { return uniform(-kPi / 2, kPi / 2); };
  // The tip held in a hole for a moment: the hand keeps the tip in the cone, the shaft sways.
  const auto dwell_in_taper = [&](const Eigen::Vector3d& hole_in_block) {
    const Rigid3 central =
        StylusWithTipAt(room.block_to_tracker * hole_in_block, tilted_up(20), roll());
    return tracker.Record(*sim::MakePivot(central, kTipInStylus, 1.5, 1.0, 5), kDwellFrames);
  };

  verify::S1Recording recording;
  // A divot beside the block for the pivot and spin calibrations.
  const Rigid3 central =
      StylusWithTipAt(room.block_to_tracker * Eigen::Vector3d(90, 175, 30), block_up, 0);
  recording.pivot = tracker.Record(*sim::MakePivot(central, kTipInStylus, 25, 5, 30),
                                   static_cast<int>(20 * kFrameRateHz));
  recording.spin = tracker.Record(*sim::MakeSpin(central, kTipInStylus, kShaftInStylus, 90, 10),
                                  static_cast<int>(10 * kFrameRateHz));
  for (int id : plan.fiducial_hole_ids) {
    recording.fiducials.push_back(dwell_in_taper(verify::HoleById(block, id).position_mm));
  }
  for (const verify::SurfaceSample& s :
       verify::BlockSurfaceSamples(block, kSurfacePoints, static_cast<std::uint32_t>(seed))) {
    // On a wall the shaft leans out and up; on a plateau it stands up, tilted.
    const Eigen::Vector3d shaft = s.normal.z() > 0.5
                                      ? tilted_up(15)
                                      : Eigen::Vector3d(block_rotation * s.normal + 1.2 * block_up);
    const Rigid3 pose = StylusWithTipAt(room.block_to_tracker * s.point_mm, shaft, roll());
    const verify::Capture one = tracker.Record(*sim::MakeStatic(pose), 1);
    recording.surface.push_back(one.front());
  }
  for (int id : plan.target_hole_ids) {
    recording.targets.push_back(dwell_in_taper(verify::HoleById(block, id).position_mm));
  }
  for (int id : plan.axis_hole_ids) {
    // The probe 5 mm deep in the hole: its shaft is the hole's axis; the hand turns it a little.
    const ostnav::preop::BlockHole& hole = verify::HoleById(block, id);
    const Eigen::Vector3d tip = room.block_to_tracker * (hole.position_mm - 5 * hole.axis);
    const Rigid3 pose = StylusWithTipAt(tip, block_rotation * hole.axis, roll());
    recording.axis_holes.push_back(
        tracker.Record(*sim::MakeSpin(pose, kTipInStylus, kShaftInStylus, 20, 1.0), kDwellFrames));
  }
  return recording;
}

int Run(const Options& o) {
  std::cerr << "ostnav-verify: designing the accuracy block (seed " << kBlockSeed
            << ") and its surface (" << kMeshVoxelMm << " mm voxels)\n";
  const ostnav::preop::AccuracyBlock block = ostnav::preop::DesignAccuracyBlock(kBlockSeed);
  const ostnav::registration::ClosestPointTree surface(
      ostnav::preop::AccuracyBlockMesh(block, kMeshVoxelMm));
  const verify::S1Plan plan = verify::PlanS1Session(block);
  const Room room = MakeRoom(o.noise_mm);

  std::cerr << "ostnav-verify: simulating the session (Vicra, " << o.noise_mm
            << " mm RMS per marker, seed " << o.seed << "): pivot, spin, "
            << plan.fiducial_hole_ids.size() << " fiducial holes, " << kSurfacePoints
            << " surface points, " << plan.target_hole_ids.size() << " target holes, "
            << plan.axis_hole_ids.size() << " through holes\n";
  const verify::S1Recording recording = SimulateSession(room, block, plan, o.seed);

  // The truth of every stage, for the breakdown.
  verify::S1Options options;
  options.injected_tip_error_mm = Eigen::Vector3d(o.inject_tip_error_mm, 0, 0);
  verify::S1Options noise_only = options;
  noise_only.injected_tip_error_mm.setZero();
  noise_only.true_tip_in_stylus_mm = kTipInStylus;
  noise_only.true_shaft_in_stylus = kShaftInStylus;
  // The image is the block frame: ReferenceToImage = inverse(BlockToTracker) * ReferenceToTracker.
  noise_only.true_reference_to_image =
      room.block_to_tracker.inverse(Eigen::Isometry) * room.reference_to_tracker;
  verify::S1Options with_calibration = options;
  with_calibration.true_reference_to_image = noise_only.true_reference_to_image;

  std::cerr << "ostnav-verify: calibrating, registering and measuring\n";
  const verify::S1Evaluation full = verify::EvaluateS1(recording, plan, block, surface, options);
  std::cerr << "ostnav-verify: again with the truth in place of each stage\n";
  const verify::S1Evaluation stage_noise =
      verify::EvaluateS1(recording, plan, block, surface, noise_only);
  const verify::S1Evaluation stage_calibration =
      verify::EvaluateS1(recording, plan, block, surface, with_calibration);
  for (const std::string& warning : full.warnings) {
    std::cerr << "ostnav-verify: warning: " << warning << "\n";
  }

  const verify::AccuracyTable table = verify::Tabulate(full.holes);
  const verify::AccuracyTable noise_table = verify::Tabulate(stage_noise.holes);
  const verify::AccuracyTable calibration_table = verify::Tabulate(stage_calibration.holes);
  const double mean_distance = table.total.distance_mm.mean;
  const double mean_angle = table.total.angle_deg.mean;
  const bool all_measured =
      table.total.distance_mm.count == static_cast<int>(plan.target_hole_ids.size()) &&
      table.total.angle_deg.count == static_cast<int>(plan.axis_hole_ids.size());
  const bool passed =
      all_measured && mean_distance <= o.max_mean_distance_mm && mean_angle <= o.max_mean_angle_deg;
  const double tip_error_mm = (full.tip_in_stylus_mm - kTipInStylus).norm();
  const double shaft_error_deg = ostnav::DegreesFromRadians(
      std::acos(std::clamp(full.shaft_in_stylus.dot(kShaftInStylus), -1.0, 1.0)));

  verify::ReportContext context;
  context.title = "ostnav accuracy verification (simulated)";
  context.protocol =
      Join("S1 accuracy block: pivot + axis calibration, 6 fiducial holes + ICP on ",
           std::to_string(kSurfacePoints), " surface points, 100 target holes, 30 through holes");
  context.notes.push_back(Join("Tracker: simulated Polaris Vicra, ", Fixed(o.noise_mm, 2),
                               " mm RMS per marker, seed ", std::to_string(o.seed),
                               "; block design seed ", std::to_string(kBlockSeed), "."));
  context.notes.push_back(Join("Pivot: RMS ", Fixed(full.pivot.rms_mm), " mm, tip ",
                               Fixed(tip_error_mm), " mm from the truth; axis: wobble ",
                               Fixed(full.axis.wobble_rms_deg), " deg RMS, ",
                               Fixed(shaft_error_deg), " deg from the truth."));
  context.notes.push_back(Join("Registration: FRE ", Fixed(full.registration.paired.fre_mm),
                               " mm on ", std::to_string(plan.fiducial_hole_ids.size()),
                               " fiducials, ICP RMS ", Fixed(full.registration.icp.rms_mm), " mm, ",
                               full.registration.accepted ? "accepted" : "NOT accepted", "."));
  if (o.inject_tip_error_mm != 0) {
    context.notes.push_back(Join("A tip error of ", Fixed(o.inject_tip_error_mm, 2),
                                 " mm was injected on purpose into the pivot calibration."));
  }
  context.notes.push_back(Join("Mean angular error by stage (deg): tracker noise only ",
                               Fixed(noise_table.total.angle_deg.mean), ", + calibrations ",
                               Fixed(calibration_table.total.angle_deg.mean), ", + registration ",
                               Fixed(mean_angle), "."));
  const std::string verdict =
      Join(passed ? "PASSED" : "FAILED", " the acceptance limits: mean distance error ",
           Fixed(mean_distance), " mm (limit ", Fixed(o.max_mean_distance_mm),
           "), mean angular error ", Fixed(mean_angle), " deg (limit ", Fixed(o.max_mean_angle_deg),
           ")", all_measured ? "" : ", some holes not measured");
  context.notes.push_back(verdict);
  for (const std::string& warning : full.warnings)
    context.notes.push_back(Join("Warning: ", warning));
  context.stage_breakdown_mm = {
      {"tracker noise only", noise_table.total.distance_mm.mean},
      {"+ pivot and axis calibration", calibration_table.total.distance_mm.mean},
      {"+ registration (the full run)", mean_distance}};
  const verify::ReportFiles files = verify::WriteAccuracyReport(o.out, full.holes, context);

  if (o.json) {
    nlohmann::ordered_json json = nlohmann::ordered_json::parse(verify::AccuracySummaryJson(table));
    json["stages"] = nlohmann::ordered_json::array();
    const auto stage = [](const char* name, const verify::AccuracyTable& t) {
      return nlohmann::ordered_json{{"stage", name},
                                    {"mean_distance_mm", t.total.distance_mm.mean},
                                    {"mean_angle_deg", t.total.angle_deg.mean}};
    };
    json["stages"].push_back(stage("tracker noise only", noise_table));
    json["stages"].push_back(stage("+ pivot and axis calibration", calibration_table));
    json["stages"].push_back(stage("+ registration", table));
    json["acceptance"] = {{"max_mean_distance_mm", o.max_mean_distance_mm},
                          {"max_mean_angle_deg", o.max_mean_angle_deg},
                          {"passed", passed}};
    json["calibration"] = {
        {"pivot_rms_mm", full.pivot.rms_mm},  {"pivot_confident", full.pivot.confident()},
        {"tip_error_mm", tip_error_mm},       {"axis_wobble_rms_deg", full.axis.wobble_rms_deg},
        {"shaft_error_deg", shaft_error_deg}, {"injected_tip_error_mm", o.inject_tip_error_mm}};
    json["registration"] = {{"fre_mm", full.registration.paired.fre_mm},
                            {"icp_rms_mm", full.registration.icp.rms_mm},
                            {"accepted", full.registration.accepted}};
    json["report"] = {
        {"csv", files.csv.string()}, {"json", files.json.string()}, {"html", files.html.string()}};
    json["warnings"] = full.warnings;
    std::cout << json.dump(2) << "\n";
  } else {
    std::cout << verify::FormatAccuracyTable(table);
    std::cout << "mean distance error by stage (mm): tracker noise only "
              << Fixed(noise_table.total.distance_mm.mean) << ", + pivot and axis calibration "
              << Fixed(calibration_table.total.distance_mm.mean) << ", + registration "
              << Fixed(mean_distance) << "\n";
    std::cout << "mean angular error by stage (deg): tracker noise only "
              << Fixed(noise_table.total.angle_deg.mean) << ", + pivot and axis calibration "
              << Fixed(calibration_table.total.angle_deg.mean) << ", + registration "
              << Fixed(mean_angle) << "\n";
    std::cout << verdict << "\n";
    std::cout << "report: " << files.html.string() << "\n";
  }
  std::cerr << "ostnav-verify: " << verdict << "\n";
  return passed ? 0 : 2;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  try {
    options = ParseArguments(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << "ostnav-verify: " << e.what() << "\n" << kUsage;
    return 2;
  }
  try {
    return Run(options);
  } catch (const ostnav::RefusedInput& e) {
    std::cerr << "ostnav-verify: refused: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ostnav-verify: error: " << e.what() << "\n";
    return 1;
  }
}
