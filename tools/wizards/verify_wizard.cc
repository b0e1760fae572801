// `ostnav-verify --live`: the wizard of a live accuracy-block verification
// (tools/wizards/verify_wizard.h).
#include "tools/wizards/verify_wizard.h"

#include "calibration/landmark_detector.h"
#include "core/clock.h"
#include "core/refused_input.h"
#include "core/transform_repository.h"
#include "preop/accuracy_block.h"
#include "tools/cli/options.h"
#include "tools/wizards/live_wizards.h"
#include "tools/wizards/wizard_session.h"
#include "tools/wizards/wizard_terminal.h"
#include "verify/accuracy_report.h"
#include "verify/live_touches.h"
#include "verify/s1_plan.h"
#include "verify/shaft_dwell.h"

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <cmath>
#include <iostream>
#include <map>
#include <set>
#include <stdexcept>

namespace ostnav::wizards {

const char* const kLiveVerifyUsage =
    R"(  ostnav-verify --live --server HOST:PORT --registration REG.json --out DIR [--secret-file F]
                [--tool Stylus] [--reference Reference] [--image-frame Image]
                [--holes 100] [--through-holes 30] [--dwell-s 1] [--tip-radius-mm 0]
                [--gate-mm 5] [--far-gate-mm 20] [--timeout-s 1800]
                [--max-mean-distance-mm 0.5] [--max-mean-angle-deg 0.6] [--json]
      the S1 accuracy-block verification with a real tracker through a running ostnav-server:
      the stylus pivot- and axis-calibrated (the server streams <Tool>TipTo<Reference>), the
      block registered (REG.json, the file the points or surface wizard saved:
      <Reference>To<Image>). The wizard names the hole to take next: for a target hole hold the
      tip still in it for a second while rocking the shaft; for a through hole slide the stylus
      in and hold it still for a second. Progress and the running errors; then the per-region
      table and DIR/holes.csv, summary.json, report.html
      --holes          target (taper) holes for distance errors, 0 to 100 (default 100, the S1
                       plan), spread over the 9 regions
      --through-holes  through holes for angular errors, 0 to 30 (default 30)
      --dwell-s        how long the stylus must stay still (default 1 s, PLUS's landmark rule)
      --tip-radius-mm  the probe's ball tip (its centre sits above the hole's apex; default 0)
      --gate-mm        a still tip this close to a hole is in it (default 5): in the hole asked
                       for it counts; in another hole it does not (the wizard says which)
      --far-gate-mm    near no hole but this close to the hole asked for: counted, flagged FAR
                       (a registration or calibration off shows in the report; default 20)
      --timeout-s      the session is stopped with what it has after this (default 1800)
      --secret-file    accepted for symmetry with the other wizards (no control command is sent)
  live exit codes: 0 passed; 2 refused input or failed (over a limit, holes not measured);
  1 other errors (server unreachable, not streaming the tip)
)";

namespace {

constexpr int kPassed = 0;
constexpr int kFailed = 2;
constexpr int kErrorExit = 1;
constexpr std::uint32_t kBlockSeed = 1;  // the block of models/ and of --simulate
// The hands-free landmark rule wants the shaft to sweep (PLUS measures it at the marker origin);
// the tip frame alone is streamed, so the sweep is measured at this point up the shaft, about
// where a stylus carries its markers.
constexpr double kShaftLeverMm = 150;
// How long to wait for the server to stream the tip before giving up.
constexpr double kStreamWaitS = 3.0;

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The programs' number rules and messages (tools/cli), as this wizard's usage error.
double Number(const std::string& option, const std::string& text) {
  try {
    return cli::ParseNumber(option, text);
  } catch (const cli::UsageError& error) {
    throw UsageError(error.what());
  }
}

int WholeNumber(const std::string& option, const std::string& text, int low, int high) {
  try {
    return static_cast<int>(cli::ParseInteger(option, text, low, high));
  } catch (const cli::UsageError& error) {
    throw UsageError(error.what());
  }
}

struct VerifyOptions {
  WizardOptions session;
  std::string registration;
  std::string image_frame = "Image";
  std::string out;
  int holes = 100;
  int through_holes = 30;
  double dwell_s = 1.0;
  verify::LiveTouchOptions touch;
  double timeout_s = 1800;
  double max_mean_distance_mm = 0.5;
  double max_mean_angle_deg = 0.6;
  bool json = false;
};

VerifyOptions ParseOptions(const std::vector<std::string>& args) {
  const std::set<std::string> valued = {"--server",
                                        "--secret-file",
                                        "--tool",
                                        "--reference",
                                        "--registration",
                                        "--image-frame",
                                        "--out",
                                        "--holes",
                                        "--through-holes",
                                        "--dwell-s",
                                        "--timeout-s",
                                        "--tip-radius-mm",
                                        "--gate-mm",
                                        "--far-gate-mm",
                                        "--max-mean-distance-mm",
                                        "--max-mean-angle-deg"};
  std::map<std::string, std::string> values;
  bool json = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& name = args[i];
    if (name == "--live") continue;
    if (name == "--json") {
      json = true;
      continue;
    }
    if (valued.count(name) == 0) throw UsageError(Cat("--live: unknown option '", name, "'"));
    if (values.count(name) != 0) throw UsageError(Cat(name, " is given twice"));
    if (i + 1 >= args.size()) throw UsageError(Cat(name, " needs a value"));
    values[name] = args[++i];
  }
  auto required = [&](const std::string& name) {
    const auto found = values.find(name);
    if (found == values.end()) throw UsageError(Cat("--live: ", name, " is required"));
    return found->second;
  };
  auto positive = [&](const std::string& name, double* value, double high) {
    if (values.count(name) == 0) return;
    *value = Number(name, values[name]);
    if (*value <= 0 || *value > high) {
      throw UsageError(Cat(name, " must be positive and at most ", Fixed(high, 0)));
    }
  };
  VerifyOptions o;
  o.json = json;
  try {
    ParseServerAddress(required("--server"), &o.session.host, &o.session.port);
  } catch (const WizardError& error) {
    throw UsageError(error.what());
  }
  if (values.count("--secret-file")) o.session.secret = ReadSecretFile(values["--secret-file"]);
  o.registration = required("--registration");
  o.out = required("--out");
  if (values.count("--tool")) o.session.tool = values["--tool"];
  if (values.count("--reference")) o.session.reference = values["--reference"];
  if (values.count("--image-frame")) o.image_frame = values["--image-frame"];
  if (values.count("--holes")) o.holes = WholeNumber("--holes", values["--holes"], 0, 100);
  if (values.count("--through-holes")) {
    o.through_holes = WholeNumber("--through-holes", values["--through-holes"], 0, 30);
  }
  if (o.holes + o.through_holes == 0) throw UsageError("--holes and --through-holes are both 0");
  positive("--dwell-s", &o.dwell_s, 10);
  if (o.dwell_s < 0.2) throw UsageError("--dwell-s must be at least 0.2 s");
  positive("--timeout-s", &o.timeout_s, 86400);
  if (values.count("--tip-radius-mm")) {
    o.touch.tip_radius_mm = Number("--tip-radius-mm", values["--tip-radius-mm"]);
    if (o.touch.tip_radius_mm < 0 || o.touch.tip_radius_mm > 5) {
      throw UsageError("--tip-radius-mm must be from 0 to 5");
    }
  }
  positive("--gate-mm", &o.touch.gate_mm, 50);
  positive("--far-gate-mm", &o.touch.far_gate_mm, 500);
  if (o.touch.far_gate_mm < o.touch.gate_mm) {
    throw UsageError("--far-gate-mm must not be smaller than --gate-mm");
  }
  positive("--max-mean-distance-mm", &o.max_mean_distance_mm, 1e6);
  positive("--max-mean-angle-deg", &o.max_mean_angle_deg, 180);
  return o;
}

// <Reference>To<Image> from the registration file. Throws RefusedInput naming the file.
Rigid3 ReadRegistration(const std::string& path, const std::string& reference,
                        const std::string& image_frame) {
  TransformRepository repository;
  try {
    repository.LoadStatic(path);
  } catch (const std::exception& error) {
    throw RefusedInput(Cat("--registration: ", error.what()));
  }
  const TransformResult result = repository.Get(reference, image_frame, 0.0);
  if (!result.ok()) {
    throw RefusedInput(Cat("--registration ", path, ": has no ", reference, "To", image_frame,
                           " (nor ", image_frame, "To", reference, "): ", result.reason));
  }
  return result.pose.transform;
}

std::string HoleText(const preop::AccuracyBlock& block, int id) {
  const preop::BlockHole& hole = verify::HoleById(block, id);
  return Cat(hole.kind == preop::HoleKind::kThrough ? "through hole " : "hole ", std::to_string(id),
             " (region ", std::to_string(hole.region), ") at ", PointText(hole.position_mm), " mm");
}

// What to do in the hole asked for.
std::string HowToTake(const preop::AccuracyBlock& block, int id) {
  return verify::HoleById(block, id).kind == preop::HoleKind::kThrough
             ? "slide the stylus in and hold it still"
             : "hold the tip still in it while rocking the shaft";
}

// One streamed pose as a TimedPose: not OK when the server said so or the matrix is not rigid.
TimedPose ToTimedPose(const igtl::LatestTransform& latest) {
  TimedPose pose;
  pose.timestamp_s = FromIgtlTimestamp(latest.transform.timestamp);
  pose.status = latest.transform.status;
  if (!pose.ok()) return pose;
  try {
    pose.transform = FromMatrix(latest.transform.from_to_to);
  } catch (const std::exception&) {
    pose.status = PoseStatus::kInvalid;
  }
  return pose;
}

// The line said for one judged still stylus (empty for a repeat).
std::string TouchLine(const verify::LiveTouches& touches, const verify::LiveTouch& t,
                      const verify::LiveTouchOptions& gates) {
  const preop::AccuracyBlock& block = touches.block();
  const std::string asked = HoleText(block, t.asked_hole_id);
  switch (t.outcome) {
    case verify::TouchOutcome::kRepeat:
      return {};
    case verify::TouchOutcome::kNearOtherHole:
      return Cat("the stylus is still near ", HoleText(block, t.hole_id), ", not the ", asked,
                 " asked for: not counted; take ", asked);
    case verify::TouchOutcome::kNearNoHole:
      return Cat("a still stylus ", Fixed(t.distance_to_asked_mm, 1), " mm from the ", asked,
                 ", near no hole of the block: ignored");
    case verify::TouchOutcome::kCounted:
    case verify::TouchOutcome::kCountedFar:
      break;
  }
  std::string line = t.kind == preop::HoleKind::kThrough
                         ? Cat(asked, ": angular error ", Fixed(t.angle_error_deg, 2), " deg")
                         : Cat(asked, ": distance error ", Fixed(t.error_mm), " mm");
  if (t.outcome == verify::TouchOutcome::kCountedFar) {
    line += Cat(" (FAR: ", Fixed(t.distance_to_asked_mm, 1), " mm from it and no hole within ",
                Fixed(gates.gate_mm, 1),
                " mm; counted for the hole asked for: check the registration and the tip)");
  }
  const verify::ErrorStatistics distance = touches.RunningDistance();
  const verify::ErrorStatistics angle = touches.RunningAngle();
  line += Cat("; ", std::to_string(touches.counted().size()), " of ",
              std::to_string(touches.planned()), " measured");
  if (distance.count > 0) {
    line += Cat(", running mean ", Fixed(distance.mean), " mm (max ", Fixed(distance.max), ")");
  }
  if (angle.count > 0) {
    line += Cat(", running mean ", Fixed(angle.mean, 2), " deg (max ", Fixed(angle.max, 2), ")");
  }
  if (const std::optional<int> next = touches.Next()) {
    line += Cat("; next: ", HoleText(block, *next));
  }
  return line;
}

int Run(const VerifyOptions& o, std::istream& in, std::ostream& out, std::ostream& err) {
  // Files and the plan first: a wrong path is found before the technician starts.
  const Rigid3 reference_to_image =
      ReadRegistration(o.registration, o.session.reference, o.image_frame);
  const preop::AccuracyBlock block = preop::DesignAccuracyBlock(kBlockSeed);
  verify::LivePlan plan;
  try {
    plan = verify::PlanLiveSession(block, o.holes, o.through_holes);
  } catch (const std::invalid_argument& error) {
    throw RefusedInput(Cat("--holes/--through-holes: ", error.what()));
  }
  verify::LiveTouches touches(block, plan, reference_to_image, o.touch);

  std::ostream& text = o.json ? err : out;
  WizardTerminal terminal(in, text, Answer::kYes, !o.json && isatty(STDOUT_FILENO) == 1);
  WizardSession session(o.session);
  session.WaitForStream(1.0);
  const std::string tip_name = Cat(o.session.tool, "TipTo", o.session.reference);
  std::optional<igtl::LatestTransform> latest = session.WaitForTransform(tip_name, 0, kStreamWaitS);
  if (!latest) {
    throw WizardError(Cat("ostnav-server at ", o.session.host, ":", std::to_string(o.session.port),
                          " streams no ", tip_name, " (in ", Fixed(kStreamWaitS, 0),
                          " s): calibrate the stylus and add ", tip_name,
                          " to the config's \"publish\" list"));
  }
  terminal.Say(Cat("ostnav-verify --live: connected to ostnav-server at ", o.session.host, ":",
                   std::to_string(o.session.port), "; ",
                   session.Visibility({o.session.tool, o.session.reference})));
  terminal.Say(
      Cat("registration ", o.session.reference, "To", o.image_frame, " from ", o.registration));
  terminal.Step(Cat(
      "take the ", std::to_string(touches.planned()),
      " holes of the accuracy block "
      "in the order asked: ",
      std::to_string(plan.target_hole_ids.size()), " target holes (hold the tip still in each for ",
      Fixed(o.dwell_s, 1), " s while rocking the shaft a few centimetres), then ",
      std::to_string(plan.axis_hole_ids.size()),
      " through holes (slide the stylus in and hold it still for ", Fixed(o.dwell_s, 1), " s)"));
  terminal.Say(
      Cat("first: ", HoleText(block, *touches.Next()), ": ", HowToTake(block, *touches.Next())));

  // Both detectors follow the stream; the asked hole's kind says which one is listened to.
  calibration::LandmarkDetectorOptions landmark_options;
  landmark_options.detection_time_s = o.dwell_s;
  landmark_options.min_landmark_separation_mm = 0;  // the asked hole tells touches apart
  calibration::LandmarkDetector landmarks(Eigen::Vector3d(0, 0, kShaftLeverMm), landmark_options);
  verify::ShaftDwellOptions dwell_options;
  dwell_options.dwell_time_s = o.dwell_s;
  verify::ShaftDwellDetector dwells(dwell_options);
  Rigid3 lever = Rigid3::Identity();  // a point up the shaft as the "marker origin"
  lever.translation() = Eigen::Vector3d(0, 0, -kShaftLeverMm);

  const double until_s = NowSeconds() + o.timeout_s;
  std::uint64_t count = latest->count;
  bool timed_out = false;
  while (const std::optional<int> asked = touches.Next()) {
    if (NowSeconds() > until_s) {
      timed_out = true;
      break;
    }
    const bool through = verify::HoleById(block, *asked).kind == preop::HoleKind::kThrough;
    terminal.Status(Cat(session.Visibility({o.session.tool, o.session.reference}), "  ",
                        ProgressBar(static_cast<int>(touches.counted().size()),
                                    static_cast<int>(touches.planned())),
                        "  now: ", HoleText(block, *asked)));
    latest = session.WaitForTransform(tip_name, count, 0.25);
    if (!latest) continue;  // no pose: the status line shows the tools MISSING
    count = latest->count;
    const TimedPose pose = ToTimedPose(*latest);
    std::optional<verify::LiveTouch> touch;
    if (through) {
      if (const std::optional<verify::ShaftDwell> dwell = dwells.Add(pose)) {
        touch = touches.Add(dwell->tip, dwell->shaft);
      }
    } else {
      TimedPose shaft_point = pose;
      shaft_point.transform = pose.transform * lever;
      if (const std::optional<calibration::Landmark> landmark = landmarks.Add(shaft_point)) {
        touch = touches.Add(landmark->position);
      }
    }
    if (!touch) continue;
    const std::string line = TouchLine(touches, *touch, o.touch);
    if (!line.empty()) {
      terminal.EndStatus();
      terminal.Say(line);
    }
    if (touch->counted()) {
      landmarks.Reset();
      dwells.Reset();
      const std::optional<int> next = touches.Next();
      if (next && verify::HoleById(block, *next).kind != touch->kind) {
        terminal.Step(Cat("now the through holes: ", HowToTake(block, *next), " in each"));
      }
    }
  }
  terminal.EndStatus();
  if (timed_out) {
    terminal.Say(Cat("stopped after ", Fixed(o.timeout_s, 0), " s (--timeout-s) with ",
                     std::to_string(touches.Untouched().size()), " holes not measured"));
  }

  // The report, as --simulate writes it.
  const std::vector<verify::HoleMeasurement> holes = touches.Measurements();
  const verify::AccuracyTable table = verify::Tabulate(holes);
  const std::vector<int> untouched = touches.Untouched();
  const int far = touches.far_count();
  const bool distance_ok =
      plan.target_hole_ids.empty() ||
      (table.total.distance_mm.count > 0 && table.total.distance_mm.mean <= o.max_mean_distance_mm);
  const bool angle_ok =
      plan.axis_hole_ids.empty() ||
      (table.total.angle_deg.count > 0 && table.total.angle_deg.mean <= o.max_mean_angle_deg);
  const bool passed = distance_ok && angle_ok && untouched.empty();
  std::string verdict = passed ? "PASSED" : "FAILED";
  verdict += ":";
  if (!plan.target_hole_ids.empty()) {
    verdict += Cat(" mean distance error ", Fixed(table.total.distance_mm.mean), " mm (limit ",
                   Fixed(o.max_mean_distance_mm), " mm),");
  }
  if (!plan.axis_hole_ids.empty()) {
    verdict += Cat(" mean angular error ", Fixed(table.total.angle_deg.mean, 2), " deg (limit ",
                   Fixed(o.max_mean_angle_deg, 2), " deg),");
  }
  verdict += Cat(" ", std::to_string(holes.size()), " of ", std::to_string(touches.planned()),
                 " holes measured");
  if (o.json) terminal.Say(verdict);  // the summary goes to stdout; the text says it too
  verify::ReportContext context;
  context.title = "ostnav accuracy verification (live)";
  context.protocol =
      Cat("S1 accuracy block, live: ", std::to_string(plan.target_hole_ids.size()),
          " target holes touched hands-free (distance errors), ",
          std::to_string(plan.axis_hole_ids.size()), " through holes entered (angular errors)");
  context.notes.push_back(Cat("Tracking: ostnav-server at ", o.session.host, ":",
                              std::to_string(o.session.port), ", ", tip_name,
                              " (the server's pivot and axis calibration)"));
  context.notes.push_back(
      Cat("Registration: ", o.session.reference, "To", o.image_frame, " from ", o.registration));
  if (o.touch.tip_radius_mm > 0) {
    context.notes.push_back(Cat("Ball tip of ", Fixed(o.touch.tip_radius_mm, 2),
                                " mm radius: its centre is expected above each hole's apex"));
  }
  context.notes.push_back(verdict);
  if (timed_out) {
    context.notes.push_back(Cat("Warning: stopped after ", Fixed(o.timeout_s, 0), " s"));
  }
  if (!untouched.empty()) {
    std::string list;
    for (int id : untouched) list += Cat(list.empty() ? "" : ", ", std::to_string(id));
    context.notes.push_back(Cat("Warning: holes not measured: ", list));
  }
  if (far > 0) {
    context.notes.push_back(Cat("Warning: ", std::to_string(far), " measurement(s) farther than ",
                                Fixed(o.touch.gate_mm, 1),
                                " mm from every hole (counted for the hole asked for)"));
  }
  const verify::ReportFiles files = verify::WriteAccuracyReport(o.out, holes, context);

  if (o.json) {
    nlohmann::ordered_json summary =
        nlohmann::ordered_json::parse(verify::AccuracySummaryJson(table));
    nlohmann::ordered_json live;
    live["server"] = Cat(o.session.host, ":", std::to_string(o.session.port));
    live["registration"] = o.registration;
    live["holes_planned"] = touches.planned();
    live["targets_planned"] = plan.target_hole_ids.size();
    live["through_planned"] = plan.axis_hole_ids.size();
    live["holes_measured"] = holes.size();
    live["untouched"] = untouched;
    live["far_touches"] = far;
    live["timed_out"] = timed_out;
    nlohmann::ordered_json list = nlohmann::ordered_json::array();
    for (const verify::LiveTouch& t : touches.counted()) {
      nlohmann::ordered_json item = {
          {"hole_id", t.hole_id},
          {"kind", preop::ToString(t.kind)},
          {"outcome", verify::ToString(t.outcome)},
          {"tip_in_image_mm", {t.tip_in_image.x(), t.tip_in_image.y(), t.tip_in_image.z()}}};
      if (t.kind == preop::HoleKind::kTaper) {
        item["error_mm"] = t.error_mm;
      } else {
        item["angle_error_deg"] = t.angle_error_deg;
      }
      list.push_back(item);
    }
    live["measurements"] = list;
    summary["live"] = live;
    summary["acceptance"] = {{"max_mean_distance_mm", o.max_mean_distance_mm},
                             {"max_mean_angle_deg", o.max_mean_angle_deg},
                             {"passed", passed}};
    summary["report"] = {
        {"csv", files.csv.string()}, {"json", files.json.string()}, {"html", files.html.string()}};
    out << summary.dump(2) << "\n";
  } else {
    out << verify::FormatAccuracyTable(table);
    out << verdict << "\n";
    out << "report: " << files.html.string() << " (" << files.csv.string() << ", "
        << files.json.string() << ")\n";
  }
  return passed ? kPassed : kFailed;
}

}  // namespace

int RunLiveVerification(const std::vector<std::string>& args, std::istream& in, std::ostream& out,
                        std::ostream& err) {
  VerifyOptions options;
  try {
    options = ParseOptions(args);
  } catch (const UsageError& error) {
    err << "ostnav-verify: " << error.what() << "\nusage:\n" << kLiveVerifyUsage;
    return kFailed;
  } catch (const WizardError& error) {  // the secret file
    err << "ostnav-verify: " << error.what() << "\n";
    return kFailed;
  }
  try {
    return Run(options, in, out, err);
  } catch (const RefusedInput& error) {
    err << "ostnav-verify --live: refused: " << error.what() << "\n";
    return kFailed;
  } catch (const std::exception& error) {
    err << "ostnav-verify --live: error: " << error.what() << "\n";
    return kErrorExit;
  }
}

}  // namespace ostnav::wizards
