// ostnav-sim-record: writes a simulated tracking recording (a PLUS sequence file) with known
// ground truth, for tests and the demo of the offline calibration commands.
//
//   ostnav-sim-record pivot|spin|sweep --out F.igs.mha [--noise-mm 0.25] [--frames N]
//                     [--seed S] [--dropout FRACTION] [--truth T.json]
//
// A stylus (NDI 8700340 marker geometry) moves as sim/motion.h scripts it while a reference
// (8700339 geometry) stays still; the simulated Vicra sees every marker with Gaussian noise and
// refits each tool (sim/marker_measurement.h), 20 frames per second. Each frame holds
// StylusToTracker and ReferenceToTracker with their statuses: OK, or OUT_OF_VOLUME /
// PARTIALLY_OUT_OF_VOLUME from the Vicra volume, or MISSING for the seeded --dropout fraction of
// stylus frames (their matrix is then the identity, as a garbage value would be).
//
// Everything follows from --seed: the same command writes the same file.
// Exit codes: 0 written, 1 a file that cannot be written, 2 a wrong command line.
#include "core/pose_status.h"
#include "core/rigid_transform.h"
#include "core/sequence_file.h"
#include "sim/marker_measurement.h"
#include "sim/motion.h"
#include "sim/tracker_model.h"
#include "tools/cli/options.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <exception>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

constexpr const char* kUsage = R"(usage:
  ostnav-sim-record pivot|spin|sweep --out F.igs.mha [--noise-mm 0.25] [--frames N] [--seed S]
                    [--dropout FRACTION] [--truth T.json]
      pivot: the tip rests in a divot while the shaft circles a 25 degree cone (4 cycles)
      spin:  the tip rests in a divot while the stylus turns +-90 degrees about its shaft
      sweep: the stylus slides and turns between two poses (not a pivot)
)";
constexpr const char* kExitCodes = "exit codes: 0 written, 1 cannot write, 2 wrong command line\n";

// Marker positions (mm, tool frame) of NDI's passive stylus 8700340 and reference 8700339.
const std::vector<Eigen::Vector3d> kStylusMarkers = {
    {0, 0, 0}, {0, 0, 50}, {0, 25, 100}, {0, -25, 135}};
const std::vector<Eigen::Vector3d> kReferenceMarkers = {
    {0, 0, 0}, {0, 28.59, 41.02}, {0, 0, 88}, {0, -44.32, 40.45}};

// The simulated stylus: its tip is off the marker axis, and its shaft (through the tip, towards
// the markers) is not exactly the tip-to-origin line, as on a real tool.
const Eigen::Vector3d kTipInStylus(12.5, -4.0, -158.0);
const Eigen::Vector3d kShaftInStylus = Eigen::Vector3d(-4.5, 12.0, 158.0).normalized();

constexpr double kFrameRateHz = 20;  // a Vicra

struct Options {
  std::string motion;
  std::string out;
  std::string truth;
  double noise_mm = 0.25;
  int frames = 1000;
  std::uint64_t seed = 1;
  double dropout = 0;
};

using ostnav::cli::UsageError;

ostnav::cli::OptionSet DeclaredOptions() {
  ostnav::cli::OptionSet options;
  options.Positionals("pivot|spin|sweep", 1, 1)
      .Required("--out", "F.igs.mha", "the recording to write")
      .Value("--noise-mm", "S", "3D RMS noise of each marker (default 0.25, a Vicra)")
      .Value("--frames", "N", "number of frames at 20 Hz (default 1000)")
      .Value("--seed", "S", "noise seed (default 1)")
      .Value("--dropout", "FRACTION", "fraction of stylus frames reported MISSING (default 0)")
      .Value("--truth", "T.json",
             "also write the true tip offset, pivot point and shaft axis as JSON");
  return options;
}

// The synopsis, every option with its help, and the exit codes.
std::string Usage() {
  return DeclaredOptions().Usage(kUsage, kExitCodes);
}

// The options; nullopt when --help was asked for.
std::optional<Options> ParseArguments(int argc, char** argv) {
  const ostnav::cli::ParsedOptions parsed =
      DeclaredOptions().Parse(ostnav::cli::Arguments(argc, argv));
  if (parsed.help()) return std::nullopt;
  Options o;
  o.motion = parsed.positionals().front();
  if (o.motion != "pivot" && o.motion != "spin" && o.motion != "sweep") {
    throw UsageError("unknown motion '" + o.motion + "' (pivot, spin or sweep)");
  }
  o.out = parsed.Required("--out");
  o.truth = parsed.Get("--truth", "");
  o.noise_mm = parsed.Number("--noise-mm", o.noise_mm);
  if (o.noise_mm < 0) throw UsageError("--noise-mm must not be negative");
  o.frames = static_cast<int>(parsed.Integer("--frames", o.frames, 1, 1000000));
  o.seed = static_cast<std::uint64_t>(
      parsed.Integer("--seed", 1, 0, std::numeric_limits<long long>::max()));
  o.dropout = parsed.Number("--dropout", o.dropout);
  if (o.dropout < 0 || o.dropout > 1) throw UsageError("--dropout must be from 0 to 1");
  return o;
}

// The stylus's central pose: tip in a divot 0.95 m in front of the Vicra, shaft tilted so that
// the markers lean towards the tracker.
ostnav::Rigid3 CentralStylusToTracker() {
  const ostnav::Rigid3 orientation = ostnav::FromRotationVector(Eigen::Vector3d(0.4, -1.3, 0.2));
  ostnav::Rigid3 pose = orientation;
  pose.translation() = Eigen::Vector3d(30, -20, -950) - orientation.linear() * kTipInStylus;
  return pose;
}

ostnav::Rigid3 TrueReferenceToTracker() {
  return ostnav::FromRotationVector(Eigen::Vector3d(0.1, 1.4, -0.2),
                                    Eigen::Vector3d(-60, 90, -1000));
}

std::unique_ptr<ostnav::sim::Motion> MakeMotion(const Options& o) {
  const double duration_s = o.frames / kFrameRateHz;
  const ostnav::Rigid3 central = CentralStylusToTracker();
  if (o.motion == "pivot") {
    return ostnav::sim::MakePivot(central, kTipInStylus, 25, duration_s / 4, 30);
  }
  if (o.motion == "spin") {
    return ostnav::sim::MakeSpin(central, kTipInStylus, kShaftInStylus, 90, duration_s / 2);
  }
  // Slide 120 mm and turn 40 degrees, there and back once.
  ostnav::Rigid3 to = ostnav::FromRotationVector(Eigen::Vector3d(0.5, 0.3, -0.4).normalized() *
                                                 ostnav::RadiansFromDegrees(40)) *
                      central;
  to.translation() = central.translation() + Eigen::Vector3d(80, 60, -60);
  return ostnav::sim::MakeSweep(central, to, duration_s);
}

ostnav::PoseStatus StatusInVolume(const ostnav::sim::MeasurementVolume& volume,
                                  const std::vector<Eigen::Vector3d>& markers_in_tracker) {
  switch (ostnav::sim::ClassifyMarkers(volume, markers_in_tracker, 3)) {
    case ostnav::sim::VolumeState::kInside:
      return ostnav::PoseStatus::kOk;
    case ostnav::sim::VolumeState::kPartiallyOutside:
      return ostnav::PoseStatus::kPartiallyOutOfVolume;
    case ostnav::sim::VolumeState::kOutside:
      break;
  }
  return ostnav::PoseStatus::kOutOfVolume;
}

ostnav::SequenceTransform Measured(const std::string& name,
                                   const std::vector<Eigen::Vector3d>& markers,
                                   const ostnav::Rigid3& tool_to_tracker, const Options& o,
                                   const ostnav::sim::MeasurementVolume& volume,
                                   std::mt19937_64& rng) {
  const ostnav::sim::MarkerMeasurement m =
      ostnav::sim::MeasureTool(markers, tool_to_tracker, o.noise_mm, rng);
  ostnav::SequenceTransform t;
  t.name = name;
  t.matrix = m.measured_tool_to_tracker.matrix();
  t.status = StatusInVolume(volume, m.markers_in_tracker);
  return t;
}

ostnav::Sequence Record(const Options& o) {
  const ostnav::sim::TrackerModel vicra = ostnav::sim::VicraModel();
  const std::unique_ptr<ostnav::sim::Motion> motion = MakeMotion(o);
  const ostnav::Rigid3 reference_to_tracker = TrueReferenceToTracker();
  std::mt19937_64 rng(o.seed);
  std::bernoulli_distribution dropped(o.dropout);

  ostnav::Sequence sequence;
  sequence.pixels.width = 0;
  sequence.pixels.height = 0;
  for (int i = 0; i < o.frames; ++i) {
    ostnav::SequenceFrame frame;
    frame.timestamp_s = i / kFrameRateHz;
    frame.frame_number = 3 * i;  // the Vicra's frame counter runs at 60 Hz
    ostnav::SequenceTransform stylus =
        Measured("StylusToTracker", kStylusMarkers, motion->ToolToTracker(frame.timestamp_s), o,
                 vicra.volume, rng);
    if (dropped(rng)) {
      stylus.status = ostnav::PoseStatus::kMissing;
      stylus.matrix.setIdentity();
    }
    frame.transforms.push_back(stylus);
    frame.transforms.push_back(Measured("ReferenceToTracker", kReferenceMarkers,
                                        reference_to_tracker, o, vicra.volume, rng));
    sequence.frames.push_back(frame);
  }
  return sequence;
}

std::vector<double> Json3(const Eigen::Vector3d& v) {
  return {v.x(), v.y(), v.z()};
}

void WriteTruth(const Options& o) {
  const ostnav::Rigid3 reference_to_tracker = TrueReferenceToTracker();
  const Eigen::Vector3d pivot_in_tracker = CentralStylusToTracker() * kTipInStylus;
  nlohmann::ordered_json j;
  j["motion"] = o.motion;
  j["frames"] = o.frames;
  j["frame_rate_hz"] = kFrameRateHz;
  j["seed"] = o.seed;
  j["marker_noise_rms_mm"] = o.noise_mm;
  j["dropout"] = o.dropout;
  j["tip_offset_mm"] = Json3(kTipInStylus);  // stylus frame
  // For pivot and spin the tip stays here; a sweep has no pivot (the central pose's tip).
  j["pivot_point_mm"] = Json3(reference_to_tracker.inverse(Eigen::Isometry) * pivot_in_tracker);
  j["pivot_point_in_tracker_mm"] = Json3(pivot_in_tracker);
  // The shaft (stylus frame, unit, from the tip towards the markers). The pivot motion's spin
  // turns about the tip-to-origin line instead; only the spin recording reveals this axis.
  j["axis"] = Json3(kShaftInStylus);
  j["ReferenceToTracker"] = ostnav::ToRowMajor(reference_to_tracker);
  std::ofstream file(o.truth);
  file << j.dump(2) << "\n";
  file.close();
  if (!file) throw std::runtime_error("cannot write " + o.truth);
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  try {
    const std::optional<Options> parsed = ParseArguments(argc, argv);
    if (!parsed) {
      std::cout << Usage();
      return 0;
    }
    options = *parsed;
  } catch (const UsageError& e) {
    std::cerr << "ostnav-sim-record: " << e.what() << "\n" << Usage();
    return 2;
  }
  try {
    ostnav::WriteSequenceFile(options.out, Record(options));
    if (!options.truth.empty()) WriteTruth(options);
  } catch (const std::exception& e) {
    std::cerr << "ostnav-sim-record: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
