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

#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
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

// The programs' number rules and messages (tools/cli), as this wizard's usage error.
double Number(const std::string& option, const std::string& text) {
  try {
    return cli::ParseNumber(option, text);
  } catch (const cli::UsageError& error) {
    throw WizardUsageError(error.what());
  }
}

// The camera capture's range of views (the server refuses others).
constexpr int kMinCameraViews = 10;
constexpr int kMaxCameraViews = 200;

int WholeNumber(const std::string& option, const std::string& text, int low, int high) {
  try {
    return static_cast<int>(cli::ParseInteger(option, text, low, high));
  } catch (const cli::UsageError& error) {
    throw WizardUsageError(error.what());
  }
}

}  // namespace

LiveOptions ParseLiveArguments(const std::vector<std::string>& args, std::string* kind) {
  static const std::set<std::string> kinds = {"pivot",   "axis",     "points",
                                              "surface", "hand-eye", "camera"};
  if (args.empty() || kinds.count(args.front()) == 0) {
    throw WizardUsageError("live needs a wizard: pivot, axis, points, surface, hand-eye or camera");
  }
  *kind = args.front();
  const std::set<std::string> common = {"--server",
                                        "--secret-file",
                                        "--tool",
                                        "--reference",
                                        "--poses",
                                        "--timeout-s",
                                        "--scenario-zero-unix-s",
                                        "--start-at-scenario-s"};
  std::map<std::string, std::set<std::string>> specific = {
      {"pivot", {"--accept-rms-mm"}},
      {"axis", {"--accept-wobble-deg"}},
      {"points",
       {"--accept-rms-mm", "--fixed", "--targets", "--fle-mm", "--image-frame", "--landmark-rule"}},
      {"surface",
       {"--accept-rms-mm", "--fixed", "--targets", "--fle-mm", "--image-frame", "--landmark-rule",
        "--surface", "--surface-points", "--spacing-mm"}},
      {"hand-eye", {"--tracker", "--camera", "--accept-rotation-deg", "--accept-translation-mm"}},
      {"camera", {"--camera", "--board", "--views", "--accept-rms-px"}}};
  const std::set<std::string> flags = *kind == "points" || *kind == "surface"
                                          ? std::set<std::string>{"--yes", "--no", "--auto-match"}
                                          : std::set<std::string>{"--yes", "--no"};
  std::map<std::string, std::string> values;
  std::set<std::string> given_flags;
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& name = args[i];
    if (values.count(name) != 0 || given_flags.count(name) != 0) {
      throw WizardUsageError(Cat(name, " is given twice"));
    }
    if (common.count(name) != 0 || specific[*kind].count(name) != 0) {
      if (i + 1 >= args.size()) throw WizardUsageError(Cat(name, " needs a value"));
      values[name] = args[++i];
    } else if (flags.count(name) != 0) {
      given_flags.insert(name);
    } else {
      throw WizardUsageError(Cat("live ", *kind, ": unknown option or argument '", name, "'"));
    }
  }
  auto required = [&](const std::string& name) {
    const auto found = values.find(name);
    if (found == values.end())
      throw WizardUsageError(Cat("live ", *kind, ": ", name, " is required"));
    return found->second;
  };

  LiveOptions options;
  try {
    ParseServerAddress(required("--server"), &options.session.host, &options.session.port);
  } catch (const WizardError& error) {
    throw WizardUsageError(error.what());
  }
  options.session.secret = ReadSecretFile(required("--secret-file"));
  if (values.count("--tool")) options.session.tool = values["--tool"];
  if (values.count("--reference")) options.session.reference = values["--reference"];
  if (values.count("--poses")) {
    options.session.poses = WholeNumber("--poses", values["--poses"], 1, 100000);
  }
  if (values.count("--timeout-s")) {
    options.session.capture_timeout_s = Number("--timeout-s", values["--timeout-s"]);
    if (options.session.capture_timeout_s <= 0) throw WizardUsageError("--timeout-s must be > 0");
  }
  if (values.count("--scenario-zero-unix-s") != values.count("--start-at-scenario-s")) {
    throw WizardUsageError("--scenario-zero-unix-s and --start-at-scenario-s go together");
  }
  if (values.count("--start-at-scenario-s")) {
    options.scenario_zero_unix_s =
        Number("--scenario-zero-unix-s", values["--scenario-zero-unix-s"]);
    options.start_at_scenario_s = Number("--start-at-scenario-s", values["--start-at-scenario-s"]);
    if (*options.scenario_zero_unix_s <= 0 || *options.start_at_scenario_s < 0) {
      throw WizardUsageError(
          "--scenario-zero-unix-s must be a Unix time (> 0) and --start-at-scenario-s >= 0");
    }
  }
  if (given_flags.count("--yes") && given_flags.count("--no")) {
    throw WizardUsageError("--yes and --no contradict each other");
  }
  if (given_flags.count("--yes")) options.answer = Answer::kYes;
  if (given_flags.count("--no")) options.answer = Answer::kNo;
  if (values.count("--accept-rms-mm")) {
    options.accept_rms_mm = Number("--accept-rms-mm", values["--accept-rms-mm"]);
  }
  if (values.count("--accept-wobble-deg")) {
    options.accept_wobble_deg = Number("--accept-wobble-deg", values["--accept-wobble-deg"]);
  }
  if (*kind == "points" || *kind == "surface") {
    options.fixed_csv = required("--fixed");
    if (values.count("--targets")) options.targets_csv = values["--targets"];
    if (values.count("--fle-mm")) {
      options.fle_mm = Number("--fle-mm", values["--fle-mm"]);
      if (*options.fle_mm <= 0) throw WizardUsageError("--fle-mm must be > 0");
    }
    if (values.count("--image-frame")) options.image_frame = values["--image-frame"];
    options.auto_match = given_flags.count("--auto-match") != 0;
    if (values.count("--landmark-rule")) {
      options.landmark_rule = values["--landmark-rule"];
      if (!calibration::LandmarkRuleFromString(options.landmark_rule)) {
        throw WizardUsageError(
            Cat("--landmark-rule must be plus or filtered, not '", options.landmark_rule, "'"));
      }
    }
  }
  if (*kind == "surface") {
    options.surface_mesh = required("--surface");
    if (values.count("--surface-points")) {
      options.surface_points =
          WholeNumber("--surface-points", values["--surface-points"], 6, 100000);
    }
    if (values.count("--spacing-mm")) {
      options.spacing_mm = Number("--spacing-mm", values["--spacing-mm"]);
      if (options.spacing_mm < 0 || options.spacing_mm > 100) {
        throw WizardUsageError("--spacing-mm must be from 0 to 100");
      }
    }
  }
  if (*kind == "hand-eye") {
    options.hand_eye_camera = required("--camera");
    if (values.count("--tracker")) options.hand_eye_tracker = values["--tracker"];
    for (const std::string* name : {&options.hand_eye_tracker, &options.hand_eye_camera}) {
      try {
        TransformName::Parse(*name);
      } catch (const TransformNameError& error) {
        throw WizardUsageError(Cat("live hand-eye: '", *name, "': ", error.what()));
      }
    }
    // The capture's visibility line shows both sides: the markers' frame and the tags' frame.
    options.session.tool = TransformName::Parse(options.hand_eye_tracker).from();
    options.session.reference = TransformName::Parse(options.hand_eye_camera).from();
    for (const char* name : {"--accept-rotation-deg", "--accept-translation-mm"}) {
      if (!values.count(name)) continue;
      const double limit = Number(name, values[name]);
      if (limit <= 0) throw WizardUsageError(Cat(name, " must be > 0"));
      if (std::string(name) == "--accept-rotation-deg") {
        options.accept_rotation_deg = limit;
      } else {
        options.accept_translation_mm = limit;
      }
    }
  }
  if (*kind == "camera") {
    options.camera_device = required("--camera");
    options.board = required("--board");
    // A board or a view count the calibration cannot use is refused input (exit 2), before the
    // technician starts moving the board.
    try {
      calibration::ParseBoardSpec(options.board);
    } catch (const std::invalid_argument& error) {
      throw RefusedInput(error.what());  // "--board TEXT: what is wrong"
    }
    if (values.count("--views")) {
      try {
        options.views = WholeNumber("--views", values["--views"], kMinCameraViews, kMaxCameraViews);
      } catch (const WizardUsageError& error) {
        throw RefusedInput(Cat(error.what(), " (fewer views cannot be trusted)"));
      }
    }
    if (values.count("--accept-rms-px")) {
      options.accept_rms_px = Number("--accept-rms-px", values["--accept-rms-px"]);
      if (*options.accept_rms_px <= 0) throw WizardUsageError("--accept-rms-px must be > 0");
    }
  }
  return options;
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
    err << "ostnav-calibrate live: " << error.what() << "\nusage:\n" << kLiveUsage;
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
