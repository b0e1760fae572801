// `ostnav-calibrate live pivot`: the stylus tip offset (StylusTipToStylus) from pivoting the tip
// in a divot, captured by the server (only poses that moved 3 mm and turned 5 degrees count).
#include "tools/wizards/live_wizards.h"

#include <algorithm>
#include <sstream>

namespace ostnav::wizards {
namespace {

constexpr int kDefaultPoses = 100;
constexpr double kDefaultAcceptRmsMm = 1.0;

// The value at fraction q (0..1) of the sorted values.
double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(q * static_cast<double>(values.size() - 1) + 0.5)];
}

}  // namespace

int RunPivotWizard(WizardSession& session, WizardTerminal& terminal, const LiveOptions& options) {
  const WizardOptions& o = session.options();
  const int poses = o.poses.value_or(kDefaultPoses);
  terminal.Step(Cat("put the tip of ", o.tool,
                    " in a divot and pivot it: circle the shaft about the tip in a cone of 20 to "
                    "30 degrees, turning it about itself too, markers in view of the tracker"));
  const server::CommandReply stop = session.Capture(
      Cat("<Command Name=\"StartCapture\" Kind=\"pivot\" Tool=\"", XmlEscaped(o.tool),
          "\" Reference=\"", XmlEscaped(o.reference), "\" Poses=\"", std::to_string(poses), "\"/>"),
      terminal, "pivot poses");
  if (!stop.result) {
    return Conclude(terminal, false, Cat("the server refused the pivot: ", stop.message), "",
                    nullptr);
  }

  const std::vector<double> residuals = NumberListField(stop, "ResidualsMm");
  const double rms_mm = NumberField(stop, "RmsMm");
  const double limit_mm = options.accept_rms_mm.value_or(kDefaultAcceptRmsMm);
  terminal.Step("the result");
  std::ostringstream text;
  text << "  tip in " << o.tool << " (" << stop.Field("TransformName")
       << "): " << PointText(PointListField(stop, "TipInToolMm").front()) << " mm\n"
       << "  pivot point in " << o.reference << ": "
       << PointText(PointListField(stop, "PivotInReferenceMm").front()) << " mm\n"
       << "  poses: " << stop.Field("Taken") << " taken (" << stop.Field("Redundant")
       << " not new enough, " << stop.Field("Skipped") << " not seen), " << stop.Field("Inliers")
       << " of " << stop.Field("Usable") << " inliers, rotation spread "
       << Fixed(NumberField(stop, "RotationSpreadDeg"), 1) << " deg\n"
       << "  per-pose residuals (mm): median " << Fixed(Quantile(residuals, 0.5)) << ", 95% "
       << Fixed(Quantile(residuals, 0.95)) << ", max " << Fixed(Quantile(residuals, 1.0)) << "\n"
       << "  RMS " << Fixed(rms_mm) << " mm (limit " << Fixed(limit_mm) << " mm), quality "
       << stop.Field("Quality");
  if (!stop.Field("QualityReason").empty()) text << ": " << stop.Field("QualityReason");
  terminal.Say(text.str());

  const bool good = stop.Field("Acceptable") == "true";
  const bool within = rms_mm <= limit_mm;
  const std::string why_not =
      !good ? Cat("the pivot is poor: ", stop.Field("QualityReason"))
            : Cat("RMS ", Fixed(rms_mm), " mm is over the limit of ", Fixed(limit_mm), " mm");
  return Conclude(terminal, good && within, why_not,
                  Cat("accept this tip as the new ", stop.Field("TransformName"), "?"), [&] {
                    const server::CommandReply saved =
                        session.SendOk(R"(<Command Name="AcceptCalibration"/>)");
                    terminal.Say(Cat("saved ", saved.Field("TransformName"), " version ",
                                     saved.Field("Version"), " in ", saved.Field("File")));
                  });
}

}  // namespace ostnav::wizards
