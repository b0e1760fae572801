// `ostnav-calibrate live camera`: a camera's intrinsics and lens distortion from a calibration
// board shown to it. The camera belongs to the server (a V4L2 camera can be opened by one process
// only), so the server captures (StartCapture Kind="camera", server/commands/command_handler.h):
// it looks for the board in the camera's frames and takes a view only when the board shows a new
// tilt or lies in a new part of the image. The wizard shows, live, whether the board is seen, how
// many views are taken, which image regions still have none and the tilt spread; then the
// solved camera (fx, fy, cx, cy, distortion), the RMS and every view's reprojection error against
// the limit. On accept the server writes the camera's intrinsics file as a new version (the
// previous kept); on reject nothing is written.
#include "tools/wizards/live_wizards.h"

#include "core/clock.h"
#include "core/refused_input.h"

#include <algorithm>
#include <chrono>
#include <sstream>
#include <thread>

namespace ostnav::wizards {
namespace {

constexpr int kDefaultViews = 15;
constexpr double kDefaultAcceptRmsPx = 1.0;
constexpr double kProgressPollS = 0.2;
// The calibration needs board normals this far apart (CameraCalibrationOptions).
constexpr double kWantedTiltSpreadDeg = 20;

const char* const kRegionNames[9] = {"top-left",    "top",    "top-right",
                                     "left",        "centre", "right",
                                     "bottom-left", "bottom", "bottom-right"};

// "Coverage" ("a b c;d e f;g h i") as nine counts, row by row.
std::vector<int> CoverageCounts(const server::CommandReply& reply) {
  std::string text = reply.Field("Coverage");
  std::replace(text.begin(), text.end(), ';', ' ');
  std::istringstream numbers(text);
  std::vector<int> counts;
  for (int count; numbers >> count;) counts.push_back(count);
  if (counts.size() != 9) {
    throw WizardError(
        Cat("the server's Coverage is not 9 counts: '", reply.Field("Coverage"), "'"));
  }
  return counts;
}

// "no view yet: top-left, bottom-right" (the regions to move the board to), or "" when every
// region has one.
std::string MissingRegions(const std::vector<int>& counts) {
  std::string missing;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    if (counts[i] > 0) continue;
    missing += missing.empty() ? "no view yet: " : ", ";
    missing += kRegionNames[i];
  }
  return missing;
}

// The live line: whether the board is seen, the progress bar, the coverage and the tilt.
std::string ProgressLine(const server::CommandReply& progress) {
  const int taken = static_cast<int>(NumberField(progress, "Taken"));
  const int wanted = static_cast<int>(NumberField(progress, "Wanted"));
  std::string line =
      progress.Field("BoardSeen") == "true" ? "board SEEN      " : "board NOT SEEN  ";
  line += ProgressBar(taken, wanted);
  line += " views";
  if (progress.Field("Redundant") != "0") {
    line += Cat(" (", progress.Field("Redundant"), " not new enough)");
  }
  line += Cat("  tilt spread ", Fixed(NumberField(progress, "TiltSpreadDeg"), 0), " deg");
  const std::string missing = MissingRegions(CoverageCounts(progress));
  if (!missing.empty()) line += Cat("  ", missing);
  return line;
}

}  // namespace

int RunCameraWizard(WizardSession& session, WizardTerminal& terminal, const LiveOptions& options) {
  const int views = options.views.value_or(kDefaultViews);
  const double limit_px = options.accept_rms_px.value_or(kDefaultAcceptRmsPx);
  terminal.Step(Cat("hold the board ", options.board, " in front of camera ", options.camera_device,
                    ", all of it in the image; tilt it 20 to 40 degrees left, right, up and down, "
                    "and move it into every part of the image, corners too; hold it still a "
                    "moment at each pose (a view counts only when it shows a new tilt or a new "
                    "region)"));
  const server::CommandReply started = session.Send(Cat(
      "<Command Name=\"StartCapture\" Kind=\"camera\" Camera=\"", XmlEscaped(options.camera_device),
      "\" Board=\"", XmlEscaped(options.board), "\" Views=\"", std::to_string(views), "\"/>"));
  // The server refuses a camera it does not have (naming those it has), a board or a view count
  // it cannot use: refused input, nothing to save.
  if (!started.result) throw RefusedInput(Cat("the camera capture: ", started.message));
  terminal.Say(Cat("  the server saves an accepted calibration into ",
                   started.Field("IntrinsicsFile"), "; the views go to ",
                   started.Field("ImagesFolder")));

  const double start_s = NowSeconds();
  const double timeout_s = session.options().capture_timeout_s;
  while (true) {
    const server::CommandReply progress = session.SendOk(R"(<Command Name="GetCaptureProgress"/>)");
    const bool complete = progress.Field("Complete") == "true";
    terminal.Status(ProgressLine(progress), complete);
    if (complete) break;
    if (NowSeconds() - start_s > timeout_s) {
      terminal.Say(Cat("the capture is not complete after ", Fixed(timeout_s, 0),
                       " s: stopping it with what it has"));
      break;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(kProgressPollS));
  }
  terminal.EndStatus();
  const server::CommandReply stop = session.Send(R"(<Command Name="StopCapture"/>)");
  if (!stop.result) {
    return Conclude(terminal, false,
                    Cat("the server refused the camera calibration: ", stop.message), "", nullptr);
  }

  const double rms_px = NumberField(stop, "RmsPx");
  const std::vector<double> per_view = NumberListField(stop, "PerImagePx");
  std::vector<std::string> names;
  {
    std::istringstream text(stop.Field("ViewNames"));
    for (std::string name; text >> name;) names.push_back(name);
  }
  terminal.Step("the result");
  std::ostringstream text;
  text << "  camera " << stop.Field("Camera") << ", " << stop.Field("Width") << " x "
       << stop.Field("Height") << " px, board " << stop.Field("Board") << "\n"
       << "  fx, fy (px): " << Fixed(NumberField(stop, "Fx"), 2) << "  "
       << Fixed(NumberField(stop, "Fy"), 2) << "\n"
       << "  cx, cy (px): " << Fixed(NumberField(stop, "Cx"), 2) << "  "
       << Fixed(NumberField(stop, "Cy"), 2) << "\n"
       << "  distortion (k1 k2 p1 p2 k3):";
  for (double k : NumberListField(stop, "Distortion")) text << " " << Fixed(k, 5);
  text << "\n  views: " << stop.Field("Taken") << " taken (" << stop.Field("Redundant")
       << " not new enough, " << stop.Field("Skipped") << " frames without the board), tilt spread "
       << Fixed(NumberField(stop, "TiltSpreadDeg"), 1) << " deg (at least "
       << Fixed(kWantedTiltSpreadDeg, 0) << ")\n"
       << "  per-view RMS reprojection error (px):";
  for (std::size_t i = 0; i < per_view.size(); ++i) {
    text << "\n    " << (i < names.size() ? names[i] : Cat("view ", std::to_string(i + 1))) << "  "
         << Fixed(per_view[i]) << (per_view[i] > limit_px ? "  OVER THE LIMIT" : "");
  }
  text << "\n  RMS " << Fixed(rms_px) << " px (limit " << Fixed(limit_px) << " px), quality "
       << stop.Field("Quality");
  if (!stop.Field("QualityReason").empty()) text << ": " << stop.Field("QualityReason");
  terminal.Say(text.str());

  const bool good = stop.Field("Acceptable") == "true";
  std::string why_not;
  if (!good) {
    why_not = stop.Field("QualityReason").empty()
                  ? std::string("the server cannot save it (the camera has no intrinsics file)")
                  : Cat("the calibration is poor: ", stop.Field("QualityReason"));
  } else if (rms_px > limit_px) {
    why_not = Cat("the RMS reprojection error of ", Fixed(rms_px), " px is over the limit of ",
                  Fixed(limit_px), " px");
  }
  return Conclude(
      terminal, why_not.empty(), why_not,
      Cat("accept these as the new intrinsics of ", stop.Field("Camera"), "?"), [&] {
        const server::CommandReply saved = session.SendOk(R"(<Command Name="AcceptCalibration"/>)");
        std::string line = Cat("saved the intrinsics of ", saved.Field("Camera"), " version ",
                               saved.Field("Version"), " in ", saved.Field("File"));
        if (!saved.Field("Previous").empty()) {
          line += Cat(" (the previous kept as ", saved.Field("Previous"), ")");
        }
        line += saved.Field("InForce") == "true"
                    ? "; in force from the camera's next frame"
                    : "; the camera reads them at the server's next start";
        terminal.Say(line);
      });
}

}  // namespace ostnav::wizards
