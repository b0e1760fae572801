// `ostnav-verify --live`: the wizard of a live accuracy-block verification
// (tools/wizards/verify_wizard.h).
#include "tools/wizards/verify_wizard.h"

#include "core/refused_input.h"
#include "core/transform_repository.h"
#include "preop/accuracy_block.h"
#include "tools/wizards/live_wizards.h"
#include "tools/wizards/wizard_session.h"
#include "tools/wizards/wizard_terminal.h"
#include "verify/accuracy_report.h"
#include "verify/live_touches.h"

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <cmath>
#include <iostream>
#include <map>
#include <set>
#include <stdexcept>

namespace ostnav::wizards {

const char* const kLiveVerifyUsage =
    R"(  ostnav-verify --live --server HOST:PORT --secret-file F --registration REG.json --out DIR
                [--tool Stylus] [--reference Reference] [--image-frame Image] [--holes 20]
                [--tip-radius-mm 0] [--gate-mm 5] [--timeout-s 600]
                [--max-mean-distance-mm 0.5] [--json]
      the accuracy-block verification with a real tracker through a running ostnav-server: the
      stylus calibrated (the server's StylusTipToStylus), the block registered (REG.json, the
      file the points or surface wizard saved: <Reference>To<Image>); the wizard tells which
      hole to touch next; hold the tip still in it for a second while rocking the shaft (taken
      hands-free); progress and the running error; then the per-region table and DIR/holes.csv,
      summary.json, report.html for the holes touched
      --holes        how many taper holes (spread over the 9 regions, 16 mm apart so that
                     hands-free touches can be told apart: at most 40; default 20)
      --tip-radius-mm  the probe's ball tip (its centre sits above the hole's apex; default 0)
      --gate-mm      a touch within this of a planned hole counts for it (default 5); farther,
                     it counts for the hole asked for, flagged
      --timeout-s    the session is stopped with what it has after this (default 600)
  live exit codes: 0 passed; 2 refused input or failed (over the limit, holes not touched);
  1 other errors (server unreachable, a command refused)
)";

namespace {

constexpr int kPassed = 0;
constexpr int kFailed = 2;
constexpr int kErrorExit = 1;
constexpr std::uint32_t kBlockSeed = 1;  // the block of models/ and of --simulate

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

double Number(const std::string& option, const std::string& text) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || !std::isfinite(value)) {
    throw UsageError(Cat(option, ": '", text, "' is not a finite number"));
  }
  return value;
}

struct VerifyOptions {
  WizardOptions session;
  std::string registration;
  std::string image_frame = "Image";
  std::string out;
  int holes = 20;
  double tip_radius_mm = 0;
  double gate_mm = 5;
  double max_mean_distance_mm = 0.5;
  bool json = false;
};

VerifyOptions ParseOptions(const std::vector<std::string>& args) {
  const std::set<std::string> valued = {
      "--server",       "--secret-file",   "--tool",    "--reference",
      "--registration", "--image-frame",   "--out",     "--holes",
      "--timeout-s",    "--tip-radius-mm", "--gate-mm", "--max-mean-distance-mm"};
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
  VerifyOptions o;
  o.json = json;
  try {
    ParseServerAddress(required("--server"), &o.session.host, &o.session.port);
  } catch (const WizardError& error) {
    throw UsageError(error.what());
  }
  o.session.secret = ReadSecretFile(required("--secret-file"));
  o.registration = required("--registration");
  o.out = required("--out");
  if (values.count("--tool")) o.session.tool = values["--tool"];
  if (values.count("--reference")) o.session.reference = values["--reference"];
  if (values.count("--image-frame")) o.image_frame = values["--image-frame"];
  if (values.count("--holes")) {
    const double holes = Number("--holes", values["--holes"]);
    if (holes != std::floor(holes) || holes < 1 || holes > 100) {
      throw UsageError("--holes must be a whole number from 1 to 100");
    }
    o.holes = static_cast<int>(holes);
  }
  o.session.capture_timeout_s = 600;
  if (values.count("--timeout-s")) {
    o.session.capture_timeout_s = Number("--timeout-s", values["--timeout-s"]);
    if (o.session.capture_timeout_s <= 0) throw UsageError("--timeout-s must be > 0");
  }
  if (values.count("--tip-radius-mm")) {
    o.tip_radius_mm = Number("--tip-radius-mm", values["--tip-radius-mm"]);
    if (o.tip_radius_mm < 0 || o.tip_radius_mm > 5) {
      throw UsageError("--tip-radius-mm must be from 0 to 5");
    }
  }
  if (values.count("--gate-mm")) {
    o.gate_mm = Number("--gate-mm", values["--gate-mm"]);
    if (o.gate_mm <= 0 || o.gate_mm > 50) throw UsageError("--gate-mm must be from 0 to 50");
  }
  if (values.count("--max-mean-distance-mm")) {
    o.max_mean_distance_mm = Number("--max-mean-distance-mm", values["--max-mean-distance-mm"]);
    if (o.max_mean_distance_mm <= 0) throw UsageError("--max-mean-distance-mm must be positive");
  }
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
  const preop::BlockHole& hole = [&]() -> const preop::BlockHole& {
    for (const preop::BlockHole& h : block.holes) {
      if (h.id == id) return h;
    }
    throw std::out_of_range(Cat("no hole ", std::to_string(id)));
  }();
  return Cat("hole ", std::to_string(id), " (region ", std::to_string(hole.region), ") at ",
             PointText(hole.position_mm), " mm");
}

int Run(const VerifyOptions& o, std::istream& in, std::ostream& out, std::ostream& err) {
  // Files and the plan first: a wrong path is found before the technician starts.
  const Rigid3 reference_to_image =
      ReadRegistration(o.registration, o.session.reference, o.image_frame);
  const preop::AccuracyBlock block = preop::DesignAccuracyBlock(kBlockSeed);
  std::vector<int> plan;
  try {
    plan = verify::PlanLiveHoles(block, o.holes);
  } catch (const std::invalid_argument& error) {
    throw RefusedInput(Cat("--holes: ", error.what()));
  }
  verify::LiveTouches touches(block, plan, reference_to_image, o.gate_mm, o.tip_radius_mm);

  std::ostream& text = o.json ? err : out;
  WizardTerminal terminal(in, text, Answer::kYes, !o.json && isatty(STDOUT_FILENO) == 1);
  WizardSession session(o.session);
  session.WaitForStream(1.0);
  terminal.Say(Cat("ostnav-verify --live: connected to ostnav-server at ", o.session.host, ":",
                   std::to_string(o.session.port), "; ",
                   session.Visibility({o.session.tool, o.session.reference})));
  terminal.Say(
      Cat("registration ", o.session.reference, "To", o.image_frame, " from ", o.registration));
  terminal.Step(Cat("touch each of the ", std::to_string(plan.size()),
                    " holes of the accuracy block with the stylus tip, in the order asked, and "
                    "hold the tip still in the hole for a second while rocking the shaft (a few "
                    "centimetres)"));
  terminal.Say(Cat("first: ", HoleText(block, plan.front())));

  std::size_t seen = 0;
  auto take = [&](const std::vector<Eigen::Vector3d>& landmarks) {
    for (; seen < landmarks.size() && touches.Next(); ++seen) {
      const verify::LiveTouch t = touches.Add(landmarks[seen]);
      const verify::ErrorStatistics running = touches.Running();
      std::string line =
          Cat("hole ", std::to_string(t.hole_id), " touched: error ", Fixed(t.error_mm), " mm");
      if (!t.within_gate) {
        line += Cat(" (FAR: no planned hole within ", Fixed(o.gate_mm, 1),
                    " mm; counted for the hole asked for; check the registration)");
      } else if (t.hole_id != t.asked_hole_id) {
        line += Cat(" (not hole ", std::to_string(t.asked_hole_id), " as asked; counted for ",
                    std::to_string(t.hole_id), ")");
      }
      line +=
          Cat("; ", std::to_string(touches.touches().size()), " of ", std::to_string(plan.size()),
              ", running mean ", Fixed(running.mean), " mm, max ", Fixed(running.max), " mm");
      if (const std::optional<int> next = touches.Next()) {
        line += Cat("; next: ", HoleText(block, *next));
      }
      terminal.Say(line);
    }
  };
  const server::CommandReply stop = session.Capture(
      Cat("<Command Name=\"StartCapture\" Kind=\"landmarks\" Tool=\"", XmlEscaped(o.session.tool),
          "\" Reference=\"", XmlEscaped(o.session.reference), "\" Poses=\"",
          std::to_string(plan.size()), "\"/>"),
      terminal, "holes",
      [&](const server::CommandReply& progress) { take(PointListField(progress, "Landmarks")); });
  // A capture that found no landmark at all is refused by the server: the report says so.
  if (!stop.result) terminal.Say(Cat("ostnav-server: ", stop.message));
  if (stop.result && stop.fields.count("Landmarks") != 0 && !stop.Field("Landmarks").empty()) {
    take(PointListField(stop, "Landmarks"));
  }

  // The report, as --simulate writes it.
  const std::vector<verify::HoleMeasurement> holes = touches.Measurements();
  const verify::AccuracyTable table = verify::Tabulate(holes);
  const std::vector<int> untouched = touches.Untouched();
  int far = 0;
  for (const verify::LiveTouch& t : touches.touches()) far += t.within_gate ? 0 : 1;
  const bool within =
      table.total.distance_mm.count > 0 && table.total.distance_mm.mean <= o.max_mean_distance_mm;
  const bool passed = within && untouched.empty();
  std::string verdict = passed ? "PASSED" : "FAILED";
  verdict += Cat(": mean distance error ", Fixed(table.total.distance_mm.mean), " mm (limit ",
                 Fixed(o.max_mean_distance_mm), " mm), ", std::to_string(holes.size()), " of ",
                 std::to_string(plan.size()), " holes touched");
  verify::ReportContext context;
  context.title = "ostnav accuracy verification (live)";
  context.protocol = "S1 accuracy block, live: taper holes touched hands-free (distance errors)";
  context.notes.push_back(Cat("Tracking: ostnav-server at ", o.session.host, ":",
                              std::to_string(o.session.port), ", tool ", o.session.tool,
                              " (the server's tip calibration), reference ", o.session.reference));
  context.notes.push_back(
      Cat("Registration: ", o.session.reference, "To", o.image_frame, " from ", o.registration));
  if (o.tip_radius_mm > 0) {
    context.notes.push_back(Cat("Ball tip of ", Fixed(o.tip_radius_mm, 2),
                                " mm radius: its centre is expected above each hole's apex"));
  }
  context.notes.push_back(verdict);
  if (!stop.result) context.notes.push_back(Cat("Warning: ostnav-server: ", stop.message));
  if (!untouched.empty()) {
    std::string list;
    for (int id : untouched) list += Cat(list.empty() ? "" : ", ", std::to_string(id));
    context.notes.push_back(Cat("Warning: holes not touched: ", list));
  }
  if (far > 0) {
    context.notes.push_back(Cat("Warning: ", std::to_string(far), " touch(es) farther than ",
                                Fixed(o.gate_mm, 1),
                                " mm from every planned hole (counted for the hole asked for)"));
  }
  const verify::ReportFiles files = verify::WriteAccuracyReport(o.out, holes, context);

  if (o.json) {
    nlohmann::ordered_json summary =
        nlohmann::ordered_json::parse(verify::AccuracySummaryJson(table));
    nlohmann::ordered_json live;
    live["server"] = Cat(o.session.host, ":", std::to_string(o.session.port));
    live["registration"] = o.registration;
    live["holes_planned"] = plan.size();
    live["holes_touched"] = holes.size();
    live["untouched"] = untouched;
    live["far_touches"] = far;
    nlohmann::ordered_json list = nlohmann::ordered_json::array();
    for (const verify::LiveTouch& t : touches.touches()) {
      list.push_back(
          {{"hole_id", t.hole_id},
           {"asked_hole_id", t.asked_hole_id},
           {"error_mm", t.error_mm},
           {"within_gate", t.within_gate},
           {"tip_in_image_mm", {t.tip_in_image.x(), t.tip_in_image.y(), t.tip_in_image.z()}}});
    }
    live["touches"] = list;
    summary["live"] = live;
    summary["acceptance"] = {{"max_mean_distance_mm", o.max_mean_distance_mm}, {"passed", passed}};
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
