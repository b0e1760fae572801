// `ostnav-calibrate live points`: paired-point registration of the patient reference to the
// image (ReferenceToImage) from fiducials touched hands-free
// (tools/wizards/fiducial_registration.h).
#include "core/rigid_transform.h"
#include "core/transform_name.h"
#include "tools/wizards/fiducial_registration.h"

namespace ostnav::wizards {
namespace {

constexpr double kDefaultAcceptFreMm = 2.0;

}  // namespace

// Sends the registration to the server, which saves it as a new version.
void SaveRegistration(WizardSession& session, WizardTerminal& terminal, const std::string& name,
                      const Rigid3& value) {
  const server::CommandReply saved =
      session.SendOk(Cat("<Command Name=\"SetRegistration\" TransformName=\"", XmlEscaped(name),
                         "\" Matrix=\"", FormatRowMajor(value.matrix()), "\"/>"));
  terminal.Say(Cat("saved ", saved.Field("TransformName"), " version ", saved.Field("Version"),
                   " in ", saved.Field("File")));
}

int RunPointsWizard(WizardSession& session, WizardTerminal& terminal, const LiveOptions& options) {
  const registration::NamedPoints fixed = registration::ReadPointCsv(options.fixed_csv);
  const std::string name =
      TransformName(session.options().reference, options.image_frame).ToString();
  const FiducialRegistration fiducials =
      CollectAndRegisterFiducials(session, terminal, options, fixed);
  const double limit_mm = options.accept_rms_mm.value_or(kDefaultAcceptFreMm);
  terminal.Say(
      Cat("  ", name, " (row-major): ", FormatRowMajor(fiducials.paired.moving_to_fixed.matrix())));
  terminal.Say(
      Cat("  FRE ", Fixed(fiducials.paired.fre_mm), " mm (limit ", Fixed(limit_mm), " mm)"));
  const bool within = fiducials.paired.fre_mm <= limit_mm;
  const std::string why_not =
      fiducials.ambiguous ? Cat("the automatic correspondence is ambiguous (", fiducials.ambiguity,
                                "): name the fiducials in the file and touch them in order")
                          : Cat("FRE ", Fixed(fiducials.paired.fre_mm), " mm is over the limit of ",
                                Fixed(limit_mm), " mm");
  return Conclude(terminal, within && !fiducials.ambiguous, why_not,
                  Cat("accept this registration as the new ", name, "?"), [&] {
                    SaveRegistration(session, terminal, name, fiducials.paired.moving_to_fixed);
                  });
}

}  // namespace ostnav::wizards
