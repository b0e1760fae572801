// ostnav-verify: the accuracy-block verification of seed system S1 (issue 9).
//
//   ostnav-verify --simulate [--protocol s1|astm|both] [--noise-mm 0.25] [--seed N] --out DIR
//                 [--json] [--max-mean-distance-mm 0.5] [--max-mean-angle-deg 0.6]
//                 [--max-astm-mm 0.5] [--pointing-noise-px 2] [--inject-tip-error-mm E]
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
// --protocol astm (or both, the default) adds the ASTM F2554 measurements (verify/astm_plan.h,
// astm_evaluation.h) with the same probe calibration and registration: the block with its
// reference (one rigid phantom) at 3 placements in the Vicra's volume (centre, near left, far
// right); at each, 18 holes touched in 3 rounds, one hole touched 10 times, and the stylus held
// in one hole at tilts of 0 to 40 degrees in 4 directions, half a second each. With astm alone the
// session still calibrates and registers, but touches no S1 target or through hole.
//
// The HMD's share (verify/hmd_overlay.h): a simulated surgeon calibrates both eyes of an optical
// see-through HMD with SPAAM (20 alignments each, --pointing-noise-px per axis, the tracked point
// with the tracker's noise) while looking at the block from about 45 cm; the report gives the
// overlay error of the S1 target holes through both eyes, for the eye calibration alone and for
// what the surgeon sees (targets drawn where the registration puts them).
//
// --inject-tip-error-mm E breaks the pivot stage on purpose: the calibrated tip is moved by E mm
// sideways (along the stylus's x axis), which the verification must catch.
//
// Output: the per-region table and the ASTM table (or with --json the summary: mean_distance_mm,
// sd_distance_mm, max_distance_mm, mean_angle_deg, sd_angle_deg, max_angle_deg, regions, plus
// stages, hmd, astm, acceptance, calibration, registration and report), and DIR/holes.csv,
// astm.csv, summary.json, report.html. The acceptance limits: the S1 means (distance, angle),
// and for ASTM every bias and precision of the pooled result within --max-astm-mm. Progress goes to
// stderr. Everything follows from --seed. Exit codes: 0 the verification passed its acceptance
// limits; 2 refused input (a wrong command line, data a calibration refuses) or a verification that
// failed its limits; 1 other errors.
//
// --live runs the session with a real tracker through a running ostnav-server: the wizard tells
// which hole to touch next and takes each touch hands-free (tools/wizards/verify_wizard.h).
#include "calibration/spaam_session.h"
#include "core/pose_status.h"
#include "core/refused_input.h"
#include "core/rigid_transform.h"
#include "preop/accuracy_block.h"
#include "registration/closest_point.h"
#include "sim/marker_measurement.h"
#include "sim/motion.h"
#include "sim/tracker_model.h"
#include "tools/cli/options.h"
#include "verify/accuracy_report.h"
#include "verify/astm_evaluation.h"
#include "verify/astm_plan.h"
#include "verify/hmd_overlay.h"
#include "verify/s1_evaluation.h"
#include "verify/s1_plan.h"

#ifdef OSTNAV_LIVE_VERIFY
#include "tools/wizards/verify_wizard.h"
#endif

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <iostream>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using ostnav::Rigid3;
namespace verify = ostnav::verify;
namespace sim = ostnav::sim;

constexpr const char* kSynopsis = R"(usage:
  ostnav-verify --simulate [--protocol s1|astm|both] [--noise-mm 0.25] [--seed N] --out DIR
                [--json] [--max-mean-distance-mm 0.5] [--max-mean-angle-deg 0.6]
                [--max-astm-mm 0.5] [--pointing-noise-px 2] [--inject-tip-error-mm E]
)";
constexpr const char* kExitCodes =
    "exit codes: 0 passed, 2 refused input or failed the acceptance limits, 1 other errors\n";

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
  bool s1 = true;
  bool astm = true;
  double max_astm_mm = 0.5;
  double pointing_noise_px = 2.0;
};

using ostnav::cli::UsageError;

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

ostnav::cli::OptionSet DeclaredOptions() {
  ostnav::cli::OptionSet options;
  options.Flag("--simulate", "run the accuracy protocols in the virtual operating room")
      .Value("--protocol", "s1|astm|both",
             "s1 (the accuracy block), astm (ASTM F2554 measurements) or both (default)")
      .Value("--noise-mm", "S", "3D RMS noise of each marker of the simulated Vicra (default 0.25)")
      .Value("--seed", "N", "seed of the noise and of the scripted technician (default 1)")
      .Required("--out", "DIR", "folder for holes.csv, summary.json and report.html")
      .Flag("--json", "print the summary as JSON instead of the table")
      .Value("--max-mean-distance-mm", "D", "S1 acceptance limit (default 0.5)")
      .Value("--max-mean-angle-deg", "A", "S1 acceptance limit (default 0.6)")
      .Value("--max-astm-mm", "D",
             "ASTM acceptance limit on every pooled bias and precision (default 0.5)")
      .Value("--pointing-noise-px", "P",
             "the simulated surgeon's SPAAM pointing noise per axis (default 2)")
      .Value("--inject-tip-error-mm", "E", "move the calibrated tip sideways by E mm");
  return options;
}

// The synopsis, every option with its help, and the exit codes.
std::string Usage() {
  return DeclaredOptions().Usage(kSynopsis, kExitCodes);
}

// A positive limit, or the default.
double PositiveNumber(const ostnav::cli::ParsedOptions& parsed, const std::string& name,
                      double fallback) {
  const double value = parsed.Number(name, fallback);
  if (value <= 0) throw UsageError(Join(name, " must be positive"));
  return value;
}

// The options; nullopt after printing --help.
std::optional<Options> ParseArguments(int argc, char** argv) {
  const ostnav::cli::ParsedOptions parsed =
      DeclaredOptions().Parse(ostnav::cli::Arguments(argc, argv));
  if (parsed.help()) return std::nullopt;
  Options o;
  o.simulate = parsed.Flag("--simulate");
  o.json = parsed.Flag("--json");
  o.out = parsed.Required("--out");
  o.noise_mm = parsed.Number("--noise-mm", o.noise_mm);
  if (o.noise_mm < 0 || o.noise_mm > 2) throw UsageError("--noise-mm must be from 0 to 2");
  o.seed = static_cast<std::uint64_t>(parsed.Integer("--seed", 1, 0, 4000000000LL));
  o.max_mean_distance_mm = PositiveNumber(parsed, "--max-mean-distance-mm", o.max_mean_distance_mm);
  o.max_mean_angle_deg = PositiveNumber(parsed, "--max-mean-angle-deg", o.max_mean_angle_deg);
  o.max_astm_mm = PositiveNumber(parsed, "--max-astm-mm", o.max_astm_mm);
  const std::string protocol = parsed.Get("--protocol", "both");
  if (protocol != "s1" && protocol != "astm" && protocol != "both") {
    throw UsageError(Join("--protocol must be s1, astm or both, got '", protocol, "'"));
  }
  o.s1 = protocol != "astm";
  o.astm = protocol != "s1";
  o.pointing_noise_px = parsed.Number("--pointing-noise-px", o.pointing_noise_px);
  if (o.pointing_noise_px < 0 || o.pointing_noise_px > 50) {
    throw UsageError("--pointing-noise-px must be from 0 to 50");
  }
  o.inject_tip_error_mm = parsed.Number("--inject-tip-error-mm", 0);
  if (std::abs(o.inject_tip_error_mm) > 20) {
    throw UsageError("--inject-tip-error-mm must be from -20 to 20");
  }
  if (!o.simulate) {
#ifdef OSTNAV_LIVE_VERIFY
    throw UsageError("--simulate or --live is needed");
#else
    throw UsageError("--simulate is needed (this build has no --live)");
#endif
  }
  return o;
}

// The virtual operating room: the block in front of the Vicra, its top turned towards the
// sensor, and the patient reference on a post beside it.
struct Room {
  Rigid3 block_to_tracker;
  Rigid3 reference_to_tracker;
  sim::TrackerModel tracker = sim::VicraModel();
};

// Where the block's centre stands in the tracker frame: the S1 session's place, and the ASTM
// placements (the first is the same place). The near one stays far enough from the sensor that
// the stylus's markers, 15 to 30 cm above the block, stay inside the Vicra's front plane.
const Eigen::Vector3d kS1BlockCentreInTracker(20, -30, -950);
const std::vector<Eigen::Vector3d> kAstmBlockCentresInTracker = {
    {20, -30, -950}, {20, -170, -870}, {20, 130, -1120}};

Room MakeRoom(double noise_mm, const Eigen::Vector3d& block_centre_in_tracker) {
  Room room;
  const Eigen::Vector3d block_centre(90, 75, 16);
  const Eigen::Matrix3d turn = (Eigen::AngleAxisd(0.17, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(-0.44, Eigen::Vector3d::UnitX()))
                                   .matrix();
  room.block_to_tracker = Rigid3::Identity();
  room.block_to_tracker.linear() = turn;
  room.block_to_tracker.translation() = block_centre_in_tracker - turn * block_centre;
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

// The scripted technician's hand: how the stylus is held for each kind of step.
class Technician {
 public:
  Technician(const Room& room, std::uint64_t seed) : room_(room), tracker_(room, seed) {}

  SimulatedTracker& tracker() { return tracker_; }
  double Uniform(double low, double high) {
    return low + (high - low) * std::uniform_real_distribution<double>(0.0, 1.0)(tracker_.random());
  }
  Eigen::Matrix3d BlockRotation() const { return room_.block_to_tracker.linear(); }
  Eigen::Vector3d BlockUp() const { return BlockRotation() * Eigen::Vector3d::UnitZ(); }
  // Shaft up out of the block, tilted by up to `tilt_deg` in any direction.
  Eigen::Vector3d TiltedUp(double tilt_deg) {
    const double tilt = Uniform(0, tilt_deg) * kPi / 180, azimuth = Uniform(0, 2 * kPi);
    return BlockRotation() * Eigen::Vector3d(std::sin(tilt) * std::cos(azimuth),
                                             std::sin(tilt) * std::sin(azimuth), std::cos(tilt));
  }
  double Roll() { return Uniform(-kPi / 2, kPi / 2); }
  // The tip held in a hole for a moment: the hand keeps the tip in the cone, the shaft sways.
  // Each call is a new touch: the stylus comes down at a new tilt and roll.
  verify::Capture DwellInTaper(const Eigen::Vector3d& hole_in_block) {
    const Rigid3 central =
        StylusWithTipAt(room_.block_to_tracker * hole_in_block, TiltedUp(20), Roll());
    return tracker_.Record(*sim::MakePivot(central, kTipInStylus, 1.5, 1.0, 5), kDwellFrames);
  }
  Rigid3 InBlock(const Eigen::Vector3d& point_in_block, const Eigen::Vector3d& shaft_in_block,
                 double roll_rad) const {
    return StylusWithTipAt(room_.block_to_tracker * point_in_block,
                           BlockRotation() * shaft_in_block, roll_rad);
  }
  const Room& room() const { return room_; }

 private:
  const Room& room_;
  SimulatedTracker tracker_;
};

// The scripted technician: every step of the S1 plan, as verify::S1Recording wants it.
verify::S1Recording SimulateSession(const Room& room, const ostnav::preop::AccuracyBlock& block,
                                    const verify::S1Plan& plan, std::uint64_t seed) {
  Technician hand(room, seed);
  SimulatedTracker& tracker = hand.tracker();
  verify::S1Recording recording;
  // A divot beside the block for the pivot and spin calibrations.
  const Rigid3 central = hand.InBlock(Eigen::Vector3d(90, 175, 30), Eigen::Vector3d::UnitZ(), 0);
  recording.pivot = tracker.Record(*sim::MakePivot(central, kTipInStylus, 25, 5, 30),
                                   static_cast<int>(20 * kFrameRateHz));
  recording.spin = tracker.Record(*sim::MakeSpin(central, kTipInStylus, kShaftInStylus, 90, 10),
                                  static_cast<int>(10 * kFrameRateHz));
  for (int id : plan.fiducial_hole_ids) {
    recording.fiducials.push_back(hand.DwellInTaper(verify::HoleById(block, id).position_mm));
  }
  for (const verify::SurfaceSample& s :
       verify::BlockSurfaceSamples(block, kSurfacePoints, static_cast<std::uint32_t>(seed))) {
    // On a wall the shaft leans out and up; on a plateau it stands up, tilted.
    const Eigen::Vector3d shaft =
        s.normal.z() > 0.5
            ? hand.TiltedUp(15)
            : Eigen::Vector3d(hand.BlockRotation() * s.normal + 1.2 * hand.BlockUp());
    const Rigid3 pose = StylusWithTipAt(room.block_to_tracker * s.point_mm, shaft, hand.Roll());
    const verify::Capture one = tracker.Record(*sim::MakeStatic(pose), 1);
    recording.surface.push_back(one.front());
  }
  for (int id : plan.target_hole_ids) {
    recording.targets.push_back(hand.DwellInTaper(verify::HoleById(block, id).position_mm));
  }
  for (int id : plan.axis_hole_ids) {
    // The probe 5 mm deep in the hole: its shaft is the hole's axis; the hand turns it a little.
    const ostnav::preop::BlockHole& hole = verify::HoleById(block, id);
    const Rigid3 pose = hand.InBlock(hole.position_mm - 5 * hole.axis, hole.axis, hand.Roll());
    recording.axis_holes.push_back(
        tracker.Record(*sim::MakeSpin(pose, kTipInStylus, kShaftInStylus, 20, 1.0), kDwellFrames));
  }
  return recording;
}

// The ASTM F2554 steps at every placement of the phantom (the block with its reference).
verify::AstmRecording SimulateAstm(double noise_mm, const ostnav::preop::AccuracyBlock& block,
                                   const verify::AstmPlan& plan, std::uint64_t seed) {
  verify::AstmRecording recording;
  for (std::size_t p = 0; p < plan.placements.size(); ++p) {
    const Room room = MakeRoom(noise_mm, kAstmBlockCentresInTracker.at(p));
    // Its own noise per placement, still all from --seed.
    Technician hand(room, seed * 1000 + 101 + p);
    verify::AstmPlacementRecording placement;
    for (int round = 0; round < plan.point_rounds; ++round) {
      std::vector<verify::Capture> touches;
      for (int id : plan.point_hole_ids) {
        touches.push_back(hand.DwellInTaper(verify::HoleById(block, id).position_mm));
      }
      placement.rounds.push_back(std::move(touches));
    }
    const Eigen::Vector3d repeatable =
        verify::HoleById(block, plan.repeatability_hole_id).position_mm;
    for (int touch = 0; touch < plan.repeatability_touches; ++touch) {
      placement.repeatability.push_back(hand.DwellInTaper(repeatable));
    }
    // Held in one hole at every planned tilt, towards each direction around the hole's axis
    // (rolled any way about the shaft), half a second each.
    const ostnav::preop::BlockHole& hole = verify::HoleById(block, plan.orientation_hole_id);
    const Eigen::Vector3d side = hole.axis.unitOrthogonal();
    for (double tilt_deg : plan.orientation_tilts_deg) {
      const int directions = tilt_deg == 0 ? 1 : plan.orientation_azimuths;
      for (int k = 0; k < directions; ++k) {
        const Eigen::Vector3d shaft = Eigen::AngleAxisd(2 * kPi * k / directions, hole.axis) *
                                      (Eigen::AngleAxisd(tilt_deg * kPi / 180, side) * hole.axis);
        const Rigid3 held = hand.InBlock(hole.position_mm, shaft, hand.Roll());
        placement.orientation.push_back(hand.tracker().Record(
            *sim::MakePivot(held, kTipInStylus, 1.0, 0.5, 3), kDwellFrames / 2));
      }
    }
    recording.push_back(std::move(placement));
  }
  return recording;
}

// The surgeon's eyes behind an optical see-through HMD (1280 x 720 per eye, about 40 degrees
// wide): the left eye about 80 mm from the HMD's markers, the right one 63 mm to its right.
ostnav::SimulatedEye LeftEye() {
  ostnav::SimulatedEye eye;
  eye.K << 1750.0, 0.8, 652.0, 0, 1748.0, 355.0, 0, 0, 1;
  eye.hmd_to_eye = ostnav::FromRotationVector(Eigen::Vector3d(1.65, 0.15, -0.08),
                                              Eigen::Vector3d(-31.0, 12.0, 78.0));
  return eye;
}
ostnav::SimulatedEye RightEye() {
  ostnav::SimulatedEye eye = LeftEye();
  eye.K(0, 2) = 628.0;
  eye.hmd_to_eye.translation() -= Eigen::Vector3d(63.0, 0, 0);  // the eye at +x of the left one
  return eye;
}

// BlockToHMD while the surgeon looks at the block's centre from about 45 cm, above and in front
// of it (the left eye's viewing axis through the centre).
Rigid3 BlockToHmd(const ostnav::SimulatedEye& left) {
  const Eigen::Vector3d centre(90, 75, 26);
  const Eigen::Vector3d eye_in_block = centre + 450 * Eigen::Vector3d(0, -0.5, 1).normalized();
  const Eigen::Vector3d forward = (centre - eye_in_block).normalized();
  const Eigen::Vector3d right = (Eigen::Vector3d::UnitX() - forward.x() * forward).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Rigid3 eye_to_block = Rigid3::Identity();
  eye_to_block.linear().col(0) = right;
  eye_to_block.linear().col(1) = down;
  eye_to_block.linear().col(2) = forward;
  eye_to_block.translation() = eye_in_block;
  return left.hmd_to_eye.inverse(Eigen::Isometry) * eye_to_block.inverse(Eigen::Isometry);
}

nlohmann::ordered_json OverlayJson(const verify::OverlayStatistics& s) {
  return {{"mean_overlay_mm", s.mm.mean},
          {"max_overlay_mm", s.mm.max},
          {"mean_overlay_px", s.px.mean},
          {"max_overlay_px", s.px.max}};
}

bool BiasPrecisionOk(const verify::BiasPrecision& b, double limit) {
  return std::isfinite(b.bias_mm) && std::isfinite(b.precision_mm) &&
         std::abs(b.bias_mm) <= limit && b.precision_mm <= limit;
}

int Run(const Options& o) {
  std::cerr << "ostnav-verify: designing the accuracy block (seed " << kBlockSeed
            << ") and its surface (" << kMeshVoxelMm << " mm voxels)\n";
  const ostnav::preop::AccuracyBlock block = ostnav::preop::DesignAccuracyBlock(kBlockSeed);
  const ostnav::registration::ClosestPointTree surface(
      ostnav::preop::AccuracyBlockMesh(block, kMeshVoxelMm));
  const verify::S1Plan full_plan = verify::PlanS1Session(block);
  // Without S1 the session still calibrates and registers, but touches no S1 hole.
  verify::S1Plan plan = full_plan;
  if (!o.s1) plan.target_hole_ids.clear(), plan.axis_hole_ids.clear();
  const Room room = MakeRoom(o.noise_mm, kS1BlockCentreInTracker);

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
  const Rigid3 true_reference_to_image =
      room.block_to_tracker.inverse(Eigen::Isometry) * room.reference_to_tracker;
  noise_only.true_reference_to_image = true_reference_to_image;
  verify::S1Options with_calibration = options;
  with_calibration.true_reference_to_image = noise_only.true_reference_to_image;

  std::cerr << "ostnav-verify: calibrating, registering and measuring\n";
  const verify::S1Evaluation full = verify::EvaluateS1(recording, plan, block, surface, options);
  verify::S1Evaluation stage_noise, stage_calibration;
  if (o.s1) {
    std::cerr << "ostnav-verify: again with the truth in place of each stage\n";
    stage_noise = verify::EvaluateS1(recording, plan, block, surface, noise_only);
    stage_calibration = verify::EvaluateS1(recording, plan, block, surface, with_calibration);
  }
  for (const std::string& warning : full.warnings) {
    std::cerr << "ostnav-verify: warning: " << warning << "\n";
  }

  std::optional<verify::AstmEvaluation> astm;
  verify::AstmPlan astm_plan;
  if (o.astm) {
    astm_plan = verify::PlanAstmSession(block, full_plan);
    std::cerr << "ostnav-verify: ASTM F2554 at " << astm_plan.placements.size()
              << " placements: " << astm_plan.point_hole_ids.size() << " holes x "
              << astm_plan.point_rounds << " rounds, " << astm_plan.repeatability_touches
              << " touches of one hole, the stylus held in one hole at tilts up to "
              << astm_plan.orientation_tilts_deg.back() << " degrees\n";
    astm =
        verify::EvaluateAstm(SimulateAstm(o.noise_mm, block, astm_plan, o.seed), astm_plan, block,
                             full.tip_in_stylus_mm, full.shaft_in_stylus, full.reference_to_image);
    for (const std::string& warning : astm->warnings) {
      std::cerr << "ostnav-verify: warning: " << warning << "\n";
    }
  }

  // The HMD's share: the S1 target holes as the surgeon sees them, looking at the block.
  std::cerr << "ostnav-verify: calibrating both eyes of the HMD (SPAAM, simulated surgeon, "
            << o.pointing_noise_px << " px pointing noise)\n";
  const ostnav::SimulatedEye left_eye = LeftEye(), right_eye = RightEye();
  const Rigid3 block_to_hmd = BlockToHmd(left_eye);
  // What the system believes: the planned hole through its registration (the HMD's own
  // tracking taken as exact here: its noise is in the SPAAM alignments).
  const Rigid3 believed_image_to_block =
      true_reference_to_image * full.reference_to_image.inverse(Eigen::Isometry);
  std::vector<Eigen::Vector3d> targets_in_hmd, believed_in_hmd;
  for (int id : full_plan.target_hole_ids) {
    const Eigen::Vector3d hole = verify::HoleById(block, id).position_mm;
    targets_in_hmd.push_back(block_to_hmd * hole);
    believed_in_hmd.push_back(block_to_hmd * (believed_image_to_block * hole));
  }
  verify::HmdOverlayOptions hmd_options;
  hmd_options.user.pointing_noise_px = o.pointing_noise_px;
  hmd_options.user.tracking_noise_mm = o.noise_mm / std::sqrt(3.0);  // per axis
  hmd_options.seed = static_cast<unsigned>(o.seed);
  const verify::HmdOverlay hmd =
      verify::SimulateHmdOverlay(left_eye, right_eye, targets_in_hmd, believed_in_hmd, hmd_options);

  const verify::AccuracyTable table = verify::Tabulate(full.holes);
  const verify::AccuracyTable noise_table = verify::Tabulate(stage_noise.holes);
  const verify::AccuracyTable calibration_table = verify::Tabulate(stage_calibration.holes);
  const double mean_distance = table.total.distance_mm.mean;
  const double mean_angle = table.total.angle_deg.mean;
  const bool all_measured =
      table.total.distance_mm.count == static_cast<int>(plan.target_hole_ids.size()) &&
      table.total.angle_deg.count == static_cast<int>(plan.axis_hole_ids.size());
  const bool s1_passed = !o.s1 || (all_measured && mean_distance <= o.max_mean_distance_mm &&
                                   mean_angle <= o.max_mean_angle_deg);
  bool astm_passed = true;
  if (astm) {
    for (const verify::BiasPrecision* b : {&astm->total.single_point, &astm->total.point_distance,
                                           &astm->total.repeatability, &astm->total.orientation}) {
      astm_passed = astm_passed && BiasPrecisionOk(*b, o.max_astm_mm);
    }
  }
  const bool passed = s1_passed && astm_passed;
  const double tip_error_mm = (full.tip_in_stylus_mm - kTipInStylus).norm();
  const double shaft_error_deg = ostnav::DegreesFromRadians(
      std::acos(std::clamp(full.shaft_in_stylus.dot(kShaftInStylus), -1.0, 1.0)));

  verify::ReportContext context;
  context.title = "ostnav accuracy verification (simulated)";
  std::string protocol;
  if (o.s1) {
    protocol =
        Join("S1 accuracy block: pivot + axis calibration, 6 fiducial holes + ICP on ",
             std::to_string(kSurfacePoints), " surface points, 100 target holes, 30 through holes");
  }
  if (o.astm) {
    protocol += Join(o.s1 ? "; " : "", "ASTM F2554 on the block at ",
                     std::to_string(astm_plan.placements.size()), " placements (",
                     std::to_string(astm_plan.point_hole_ids.size()), " holes x ",
                     std::to_string(astm_plan.point_rounds), " rounds, ",
                     std::to_string(astm_plan.repeatability_touches),
                     " touches of one hole, one hole at tilts up to ",
                     Fixed(astm_plan.orientation_tilts_deg.back(), 0), " degrees)");
  }
  context.protocol = protocol;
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
  context.notes.push_back(
      Join("HMD: SPAAM RMS ", Fixed(hmd.left.rms_px, 2), " px (left), ", Fixed(hmd.right.rms_px, 2),
           " px (right) over ", std::to_string(hmd.left.used_alignments),
           " alignments each; pointing noise ", Fixed(o.pointing_noise_px, 1), " px per axis."));
  if (o.inject_tip_error_mm != 0) {
    context.notes.push_back(Join("A tip error of ", Fixed(o.inject_tip_error_mm, 2),
                                 " mm was injected on purpose into the pivot calibration."));
  }
  if (o.s1) {
    context.notes.push_back(Join("Mean angular error by stage (deg): tracker noise only ",
                                 Fixed(noise_table.total.angle_deg.mean), ", + calibrations ",
                                 Fixed(calibration_table.total.angle_deg.mean), ", + registration ",
                                 Fixed(mean_angle), "."));
  }
  std::string verdict = Join(passed ? "PASSED" : "FAILED", " the acceptance limits:");
  if (o.s1) {
    verdict += Join(" mean distance error ", Fixed(mean_distance), " mm (limit ",
                    Fixed(o.max_mean_distance_mm), "), mean angular error ", Fixed(mean_angle),
                    " deg (limit ", Fixed(o.max_mean_angle_deg), ")",
                    all_measured ? "" : ", some holes not measured");
  }
  if (astm) {
    verdict += Join(o.s1 ? ";" : "", " ASTM bias and precision ",
                    astm_passed ? "within " : "NOT all within ", Fixed(o.max_astm_mm), " mm");
  }
  context.notes.push_back(verdict);
  for (const std::string& warning : full.warnings)
    context.notes.push_back(Join("Warning: ", warning));
  if (o.s1) {
    context.stage_breakdown_mm = {
        {"tracker noise only", noise_table.total.distance_mm.mean},
        {"+ pivot and axis calibration", calibration_table.total.distance_mm.mean},
        {"+ registration (the full run)", mean_distance}};
  }
  context.hmd_overlay = {{"HMD: SPAAM eye calibration alone", hmd.eye_calibration},
                         {"+ HMD: the targets as the surgeon sees them", hmd.as_seen}};
  context.astm = astm;
  const verify::ReportFiles files = verify::WriteAccuracyReport(o.out, full.holes, context);

  if (o.json) {
    nlohmann::ordered_json json = nlohmann::ordered_json::parse(verify::AccuracySummaryJson(table));
    json["protocol"] = o.s1 && o.astm ? "both" : (o.s1 ? "s1" : "astm");
    json["stages"] = nlohmann::ordered_json::array();
    const auto stage = [](const char* name, const verify::AccuracyTable& t) {
      return nlohmann::ordered_json{{"stage", name},
                                    {"mean_distance_mm", t.total.distance_mm.mean},
                                    {"mean_angle_deg", t.total.angle_deg.mean}};
    };
    if (o.s1) {
      json["stages"].push_back(stage("tracker noise only", noise_table));
      json["stages"].push_back(stage("+ pivot and axis calibration", calibration_table));
      json["stages"].push_back(stage("+ registration", table));
    }
    json["hmd"] = {{"eye_calibration", OverlayJson(hmd.eye_calibration)},
                   {"as_seen", OverlayJson(hmd.as_seen)},
                   {"mean_target_depth_mm", hmd.as_seen.mean_depth_mm},
                   {"spaam_rms_px", {hmd.left.rms_px, hmd.right.rms_px}},
                   {"pointing_noise_px", o.pointing_noise_px}};
    if (astm) json["astm"] = nlohmann::ordered_json::parse(verify::AstmSummaryJson(*astm));
    json["acceptance"] = {{"max_mean_distance_mm", o.max_mean_distance_mm},
                          {"max_mean_angle_deg", o.max_mean_angle_deg},
                          {"max_astm_mm", o.max_astm_mm},
                          {"s1_passed", s1_passed},
                          {"astm_passed", astm_passed},
                          {"passed", passed}};
    json["calibration"] = {
        {"pivot_rms_mm", full.pivot.rms_mm},  {"pivot_confident", full.pivot.confident()},
        {"tip_error_mm", tip_error_mm},       {"axis_wobble_rms_deg", full.axis.wobble_rms_deg},
        {"shaft_error_deg", shaft_error_deg}, {"injected_tip_error_mm", o.inject_tip_error_mm}};
    json["registration"] = {{"fre_mm", full.registration.paired.fre_mm},
                            {"icp_rms_mm", full.registration.icp.rms_mm},
                            {"accepted", full.registration.accepted}};
    json["report"] = {{"csv", files.csv.string()},
                      {"astm_csv", files.astm_csv.string()},
                      {"json", files.json.string()},
                      {"html", files.html.string()}};
    json["warnings"] = full.warnings;
    std::cout << json.dump(2) << "\n";
  } else {
    if (o.s1) {
      std::cout << verify::FormatAccuracyTable(table);
      std::cout << "mean distance error by stage (mm): tracker noise only "
                << Fixed(noise_table.total.distance_mm.mean) << ", + pivot and axis calibration "
                << Fixed(calibration_table.total.distance_mm.mean) << ", + registration "
                << Fixed(mean_distance) << "\n";
      std::cout << "mean angular error by stage (deg): tracker noise only "
                << Fixed(noise_table.total.angle_deg.mean) << ", + pivot and axis calibration "
                << Fixed(calibration_table.total.angle_deg.mean) << ", + registration "
                << Fixed(mean_angle) << "\n";
    }
    std::cout << "HMD overlay of the targets (both eyes, " << Fixed(hmd.as_seen.mean_depth_mm, 0)
              << " mm away): SPAAM alone " << Fixed(hmd.eye_calibration.mm.mean) << " mm ("
              << Fixed(hmd.eye_calibration.px.mean, 2) << " px), as the surgeon sees them "
              << Fixed(hmd.as_seen.mm.mean) << " mm (" << Fixed(hmd.as_seen.px.mean, 2) << " px)\n";
    if (astm) std::cout << verify::FormatAstmTable(*astm);
    std::cout << verdict << "\n";
    std::cout << "report: " << files.html.string() << "\n";
  }
  std::cerr << "ostnav-verify: " << verdict << "\n";
  return passed ? 0 : 2;
}

}  // namespace

int main(int argc, char** argv) {
#ifdef OSTNAV_LIVE_VERIFY
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (std::find(args.begin(), args.end(), "--live") != args.end()) {
    if (std::find(args.begin(), args.end(), "--simulate") != args.end()) {
      std::cerr << "ostnav-verify: --live and --simulate exclude each other\n" << Usage();
      return 2;
    }
    return ostnav::wizards::RunLiveVerification(args, std::cin, std::cout, std::cerr);
  }
#endif
  Options options;
  try {
    const std::optional<Options> parsed = ParseArguments(argc, argv);
    if (!parsed) {
      std::cout << Usage();
#ifdef OSTNAV_LIVE_VERIFY
      std::cout << ostnav::wizards::kLiveVerifyUsage;
#endif
      return 0;
    }
    options = *parsed;
  } catch (const UsageError& e) {
    std::cerr << "ostnav-verify: " << e.what() << "\n" << Usage();
#ifdef OSTNAV_LIVE_VERIFY
    std::cerr << ostnav::wizards::kLiveVerifyUsage;
#endif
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
