// `ostnav-calibrate live axis`: the stylus shaft direction from spinning it about its shaft with
// the tip in a divot (the tip must be calibrated first: the pivot wizard), which gives
// StylusTipToStylus with its z axis along the shaft (PLUS's tip frame).
#include "tools/wizards/live_wizards.h"

#include <sstream>

namespace ostnav::wizards {
namespace {

constexpr int kDefaultPoses = 40;
constexpr double kDefaultAcceptWobbleDeg = 1.0;

}  // namespace

int RunAxisWizard(WizardSession& session, WizardTerminal& terminal, const LiveOptions& options) {
  const WizardOptions& o = session.options();
  const int poses = o.poses.value_or(kDefaultPoses);
  terminal.Step(Cat("keep the tip of ", o.tool,
                    " in the divot, the shaft still, and spin the stylus about its shaft as far "
                    "as the markers stay in view (90 degrees or more)"));
  const server::CommandReply stop = session.Capture(
      Cat("<Command Name=\"StartCapture\" Kind=\"axis\" Tool=\"", XmlEscaped(o.tool),
          "\" Reference=\"", XmlEscaped(o.reference), "\" Poses=\"", std::to_string(poses), "\"/>"),
      terminal, "spin poses");
  if (!stop.result) {
    return Conclude(terminal, false, Cat("the server refused the axis: ", stop.message), "",
                    nullptr);
  }
  const double wobble_deg = NumberField(stop, "WobbleRmsDeg");
  const double limit_deg = options.accept_wobble_deg.value_or(kDefaultAcceptWobbleDeg);
  terminal.Step("the result");
  std::ostringstream text;
  text << "  shaft in " << o.tool << " (from the tip towards the markers): "
       << PointText(PointListField(stop, "AxisInTool").front()) << "\n"
       << "  poses: " << stop.Field("Taken") << " taken (" << stop.Field("Redundant")
       << " not new enough, " << stop.Field("Skipped") << " not seen), spin range "
       << Fixed(NumberField(stop, "SpinRangeDeg"), 1) << " deg\n"
       << "  wobble " << Fixed(wobble_deg) << " deg RMS (limit " << Fixed(limit_deg) << " deg)";
  terminal.Say(text.str());
  return Conclude(terminal, wobble_deg <= limit_deg,
                  Cat("the wobble of ", Fixed(wobble_deg), " deg RMS is over the limit of ",
                      Fixed(limit_deg), " deg"),
                  Cat("accept this shaft in the new ", stop.Field("TransformName"), "?"), [&] {
                    const server::CommandReply saved =
                        session.SendOk(R"(<Command Name="AcceptCalibration"/>)");
                    terminal.Say(Cat("saved ", saved.Field("TransformName"), " version ",
                                     saved.Field("Version"), " in ", saved.Field("File")));
                  });
}

}  // namespace ostnav::wizards
