// `ostnav-calibrate live ...`: the command line of the live wizards and what they share.
#include "calibration/calibration_board.h"
#include "calibration/landmark_detector.h"
#include "core/refused_input.h"
#include "core/transform_name.h"
#include "registration/point_csv.h"
#include "registration/triangle_mesh.h"
#include "tools/cli/options.h"
#include "tools/wizards/live_wizards.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <set>
#include <sstream>

namespace ostnav::wizards {

const char* const kLiveUsage =
    R"(  ostnav-calibrate live pivot|axis|points|surface|hand-eye|camera --server HOST:PORT --secret-file F
                        [--tool Stylus] [--reference Reference] [--poses N] [--yes | --no]
                        [--timeout-s S] [--scenario-zero-unix-s U --start-at-scenario-s T] ...
      terminal wizards against a running ostnav-server: what to do next, live tool visibility, a
      progress bar of the capture (only poses that add information count), the result and its
      quality against the acceptance limit, then accept (the server saves a new version) or
      reject (nothing is overwritten); --yes / --no answer for scripts; a scripted session
      (tools/demo.sh) starts the capture when the streamed poses reach scenario time T, its time
      0 being the Unix time U.
      pivot    [--poses 100] [--accept-rms-mm 1.0]           StylusTipToStylus from pivoting
      axis     [--poses 40] [--accept-wobble-deg 1.0]        the shaft, from spinning about it
      points   --fixed F.csv [--targets T.csv] [--fle-mm X] [--image-frame Image] [--auto-match]
               [--accept-rms-mm 2.0]   fiducials touched hands-free (hold the tip still 1 s while
               rocking the shaft); by name in the file's order, or matched automatically when the
               file has no names (or --auto-match); FRE, residuals, leave-one-out, predicted TRE;
               saves <Reference>To<Image>; [--landmark-rule plus|filtered]: PLUS's (every tip
               within 1.5 mm for 1 s) or the filtered one (the mean of 1.2 s, its standard error
               and drift under limits: for a tip that jitters more)
      surface  the points options and --surface S.stl [--surface-points 300] [--spacing-mm 2]
               [--accept-rms-mm 1.0]   fiducials first, then the tip swept over the anatomy, ICP
               from the paired-point result with the fiducials kept (S1's combined registration)
      hand-eye --camera ReferenceTagsToCamA [--tracker ReferenceToTracker] [--poses 30]
               [--accept-rotation-deg 1.0] [--accept-translation-mm 3.0]   a body with markers
               and tags moved in view of both (AX = YB): saves CamAToTracker and
               ReferenceTagsToReference
      camera   --camera CamA --board chessboard:COLSxROWS:SQUARE_MM|charuco:...|aprilgrid:...
               [--views 15 (10 to 200)] [--accept-rms-px 1.0]   a board shown to the server's
               camera at new tilts and in new image regions: intrinsics and distortion, RMS and
               per-view errors; saves the camera's intrinsics file (in force at once); an unknown
               camera, a bad board or a view count out of range is refused (exit 2)
  live exit codes: 0 accepted and saved; 1 error; 2 result not acceptable (nothing saved); 3
  rejected (nothing saved)
)";

namespace {

// The camera capture's range of views (the server refuses others).
constexpr int kMinCameraViews = 10;
constexpr int kMaxCameraViews = 200;

// The options of one kind of live wizard (the --help text is kLiveUsage).
cli::OptionSet LiveOptionSet(const std::string& kind) {
  cli::OptionSet set;
  set.Required("--server", "HOST:PORT", "the ostnav-server")
      .Required("--secret-file", "F", "the server's shared secret")
      .Value("--tool", "NAME", "the tool")
      .Value("--reference", "NAME", "the reference")
      .Value("--poses", "N", "poses to capture")
      .Value("--timeout-s", "S", "capture timeout")
      .Value("--scenario-zero-unix-s", "U", "a scripted session's time 0")
      .Value("--start-at-scenario-s", "T", "the scenario time to start at")
      .Flag("--yes", "accept")
      .Flag("--no", "reject");
  if (kind == "pivot") set.Value("--accept-rms-mm", "MM", "acceptance limit");
  if (kind == "axis") set.Value("--accept-wobble-deg", "DEG", "acceptance limit");
  if (kind == "points" || kind == "surface") {
    set.Value("--accept-rms-mm", "MM", "acceptance limit")
        .Required("--fixed", "F.csv", "fiducials in the image frame")
        .Value("--targets", "T.csv", "targets for the predicted TRE")
        .Value("--fle-mm", "MM", "fiducial localisation error")
        .Value("--image-frame", "NAME", "the image frame")
        .Value("--landmark-rule", "plus|filtered", "when a still tip is a landmark")
        .Flag("--auto-match", "match the fiducials automatically");
  }
  if (kind == "surface") {
    set.Required("--surface", "S.stl", "the anatomy's surface")
        .Value("--surface-points", "N", "surface points to collect")
        .Value("--spacing-mm", "MM", "spacing of the surface points");
  }
  if (kind == "hand-eye") {
    set.Value("--tracker", "AToTracker", "the markers' transform")
        .Required("--camera", "BToCamera", "the tags' transform")
        .Value("--accept-rotation-deg", "DEG", "acceptance limit")
        .Value("--accept-translation-mm", "MM", "acceptance limit");
  }
  if (kind == "camera") {
    set.Required("--camera", "DEVICE", "the camera")
        .Required("--board", "SPEC", "the calibration board")
        .Value("--views", "N", "views to take")
        .Value("--accept-rms-px", "PX", "acceptance limit");
  }
  return set;
}

// A limit or size that must be > 0 when given.
std::optional<double> Positive(const cli::ParsedOptions& parsed, const std::string& name) {
  const std::optional<double> value = parsed.Number(name);
  if (value && !(*value > 0)) throw WizardUsageError(Cat(name, " must be > 0"));
  return value;
}

LiveOptions ReadLiveOptions(const std::string& kind, const cli::ParsedOptions& parsed) {
  LiveOptions options;
  try {
    ParseServerAddress(parsed.Required("--server"), &options.session.host, &options.session.port);
  } catch (const WizardError& error) {
    throw WizardUsageError(error.what());
  }
  options.session.secret = ReadSecretFile(parsed.Required("--secret-file"));
  options.session.tool = parsed.Get("--tool", options.session.tool);
  options.session.reference = parsed.Get("--reference", options.session.reference);
  if (const auto poses = parsed.Integer("--poses", 1, 100000)) {
    options.session.poses = static_cast<int>(*poses);
  }
  if (const auto timeout = Positive(parsed, "--timeout-s")) {
    options.session.capture_timeout_s = *timeout;
  }
  if (parsed.Has("--scenario-zero-unix-s") != parsed.Has("--start-at-scenario-s")) {
    throw WizardUsageError("--scenario-zero-unix-s and --start-at-scenario-s go together");
  }
  options.scenario_zero_unix_s = parsed.Number("--scenario-zero-unix-s");
  options.start_at_scenario_s = parsed.Number("--start-at-scenario-s");
  if (options.start_at_scenario_s &&
      (*options.scenario_zero_unix_s <= 0 || *options.start_at_scenario_s < 0)) {
    throw WizardUsageError(
        "--scenario-zero-unix-s must be a Unix time (> 0) and --start-at-scenario-s >= 0");
  }
  if (parsed.Flag("--yes") && parsed.Flag("--no")) {
    throw WizardUsageError("--yes and --no contradict each other");
  }
  if (parsed.Flag("--yes")) options.answer = Answer::kYes;
  if (parsed.Flag("--no")) options.answer = Answer::kNo;
  if (kind == "pivot" || kind == "points" || kind == "surface") {
    options.accept_rms_mm = parsed.Number("--accept-rms-mm");
  }
  if (kind == "axis") options.accept_wobble_deg = parsed.Number("--accept-wobble-deg");
  if (kind == "points" || kind == "surface") {
    options.fixed_csv = parsed.Required("--fixed");
    options.targets_csv = parsed.Get("--targets", "");
    options.fle_mm = Positive(parsed, "--fle-mm");
    options.image_frame = parsed.Get("--image-frame", options.image_frame);
    options.auto_match = parsed.Flag("--auto-match");
    options.landmark_rule = parsed.Get("--landmark-rule", "");
    if (!options.landmark_rule.empty() &&
        !calibration::LandmarkRuleFromString(options.landmark_rule)) {
      throw WizardUsageError(
          Cat("--landmark-rule must be plus or filtered, not '", options.landmark_rule, "'"));
    }
  }
  if (kind == "surface") {
    options.surface_mesh = parsed.Required("--surface");
    options.surface_points =
        static_cast<int>(parsed.Integer("--surface-points", options.surface_points, 6, 100000));
    options.spacing_mm = parsed.Number("--spacing-mm", options.spacing_mm);
    if (options.spacing_mm < 0 || options.spacing_mm > 100) {
      throw WizardUsageError("--spacing-mm must be from 0 to 100");
    }
  }
  if (kind == "hand-eye") {
    options.hand_eye_camera = parsed.Required("--camera");
    options.hand_eye_tracker = parsed.Get("--tracker", options.hand_eye_tracker);
    for (const std::string* name : {&options.hand_eye_tracker, &options.hand_eye_camera}) {
      try {
        TransformName::Parse(*name);
      } catch (const TransformNameError& error) {
        throw WizardUsageError(Cat("'", *name, "': ", error.what()));
      }
    }
    // The capture's visibility line shows both sides: the markers' frame and the tags' frame.
    options.session.tool = TransformName::Parse(options.hand_eye_tracker).from();
    options.session.reference = TransformName::Parse(options.hand_eye_camera).from();
    options.accept_rotation_deg = Positive(parsed, "--accept-rotation-deg");
    options.accept_translation_mm = Positive(parsed, "--accept-translation-mm");
  }
  if (kind == "camera") {
    options.camera_device = parsed.Required("--camera");
    options.board = parsed.Required("--board");
    // A board or a view count the calibration cannot use is refused input (exit 2), before the
    // technician starts moving the board.
    try {
      calibration::ParseBoardSpec(options.board);
    } catch (const std::invalid_argument& error) {
      throw RefusedInput(error.what());  // "--board TEXT: what is wrong"
    }
    try {
      const auto views = parsed.Integer("--views", kMinCameraViews, kMaxCameraViews);
      if (views) options.views = static_cast<int>(*views);
    } catch (const cli::UsageError& error) {
      throw RefusedInput(Cat(error.what(), " (fewer views cannot be trusted)"));
    }
    options.accept_rms_px = Positive(parsed, "--accept-rms-px");
  }
  return options;
}

}  // namespace

LiveOptions ParseLiveArguments(const std::vector<std::string>& args, std::string* kind) {
  static const std::set<std::string> kinds = {"pivot",   "axis",     "points",
                                              "surface", "hand-eye", "camera"};
  if (args.empty() || kinds.count(args.front()) == 0) {
    throw WizardUsageError(Cat("name a wizard: pivot, axis, points, surface, hand-eye or camera",
                               args.empty() ? std::string() : Cat(" (not '", args.front(), "')")));
  }
  *kind = args.front();
  try {
    const cli::ParsedOptions parsed =
        LiveOptionSet(*kind).Parse(std::vector<std::string>(args.begin() + 1, args.end()));
    // RunLiveWizard answers --help before parsing; here it is only one more wrong word.
    if (parsed.help()) throw WizardUsageError("--help");
    return ReadLiveOptions(*kind, parsed);
  } catch (const cli::UsageError& error) {
    throw WizardUsageError(error.what());
  }
}

int Conclude(WizardTerminal& terminal, bool acceptable, const std::string& why_not,
             const std::string& question, const std::function<void()>& save) {
  if (!acceptable) {
    terminal.Say(Cat("NOT ACCEPTABLE: ", why_not, "; nothing is saved, the previous one stays"));
    return kNotAcceptable;
  }
  if (!terminal.Ask(question)) {
    terminal.Say("rejected: nothing is saved, the previous one stays in force");
    return kRejected;
  }
  save();
  return kSaved;
}

std::string XmlEscaped(const std::string& text) {
  std::string escaped;
  for (char c : text) {
    switch (c) {
      case '&':
        escaped += "&amp;";
        break;
      case '<':
        escaped += "&lt;";
        break;
      case '>':
        escaped += "&gt;";
        break;
      case '"':
        escaped += "&quot;";
        break;
      default:
        escaped += c;
    }
  }
  return escaped;
}

std::string PointText(const Eigen::Vector3d& point) {
  return Cat("(", Fixed(point.x(), 2), ", ", Fixed(point.y(), 2), ", ", Fixed(point.z(), 2), ")");
}

int RunLiveWizard(const std::vector<std::string>& args, std::istream& in, std::ostream& out,
                  std::ostream& err) {
  std::string kind;
  if (std::find(args.begin(), args.end(), "--help") != args.end() ||
      std::find(args.begin(), args.end(), "-h") != args.end()) {
    out << "usage:\n" << kLiveUsage;
    return 0;
  }
  try {
    const LiveOptions options = ParseLiveArguments(args, &kind);
    // Files first: a wrong path is found before the technician starts moving the tools.
    if (!options.fixed_csv.empty()) registration::ReadPointCsv(options.fixed_csv);
    if (!options.targets_csv.empty()) registration::ReadPointCsv(options.targets_csv);
    if (!options.surface_mesh.empty()) registration::LoadTriangleMesh(options.surface_mesh);
    WizardTerminal terminal(in, out, options.answer, isatty(STDOUT_FILENO) == 1);
    WizardSession session(options.session);
    session.WaitForStream(1.0);
    if (options.start_at_scenario_s) {
      session.WaitForScenarioTime(*options.scenario_zero_unix_s, *options.start_at_scenario_s,
                                  terminal);
    }
    if (kind == "camera") {  // the camera's frames stay in the server: no tools to show
      terminal.Say(Cat("ostnav-calibrate live camera: connected to ostnav-server at ",
                       options.session.host, ":", std::to_string(options.session.port)));
      return RunCameraWizard(session, terminal, options);
    }
    terminal.Say(Cat("ostnav-calibrate live ", kind, ": connected to ostnav-server at ",
                     options.session.host, ":", std::to_string(options.session.port), "; ",
                     session.Visibility({options.session.tool, options.session.reference})));
    if (kind == "pivot") return RunPivotWizard(session, terminal, options);
    if (kind == "axis") return RunAxisWizard(session, terminal, options);
    if (kind == "points") return RunPointsWizard(session, terminal, options);
    if (kind == "hand-eye") return RunHandEyeWizard(session, terminal, options);
    return RunSurfaceWizard(session, terminal, options);
  } catch (const WizardUsageError& error) {
    err << "ostnav-calibrate live" << (kind.empty() ? "" : " " + kind) << ": " << error.what()
        << "\nusage:\n"
        << kLiveUsage;
    return kError;
  } catch (const RefusedInput& error) {
    out << std::endl;
    err << "ostnav-calibrate live " << kind << ": NOT ACCEPTABLE: " << error.what()
        << "; nothing is saved\n";
    return kNotAcceptable;
  } catch (const std::exception& error) {
    out << std::endl;
    err << "ostnav-calibrate live " << kind << ": error: " << error.what() << "\n";
    return kError;
  }
}

}  // namespace ostnav::wizards
