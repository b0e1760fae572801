// `ostnav-calibrate live surface`: the fiducials (as the points wizard), then tip points swept
// over the anatomy and ICP onto its mesh from the paired-point result with the fiducials kept in
// the problem (registration/combined_registration.h, S1's step 6): ReferenceToImage.
#include "core/rigid_transform.h"
#include "core/transform_name.h"
#include "registration/closest_point.h"
#include "registration/combined_registration.h"
#include "registration/triangle_mesh.h"
#include "tools/wizards/fiducial_registration.h"

#include <sstream>

namespace ostnav::wizards {

void SaveRegistration(WizardSession& session, WizardTerminal& terminal, const std::string& name,
                      const Rigid3& value);  // points_wizard.cc

namespace {

constexpr double kDefaultAcceptRmsMm = 1.0;

}  // namespace

int RunSurfaceWizard(WizardSession& session, WizardTerminal& terminal, const LiveOptions& options) {
  const WizardOptions& o = session.options();
  const registration::NamedPoints fixed = registration::ReadPointCsv(options.fixed_csv);
  const registration::TriangleMesh mesh = registration::LoadTriangleMesh(options.surface_mesh);
  const registration::ClosestPointTree surface(mesh);
  const std::string name = TransformName(o.reference, options.image_frame).ToString();
  const FiducialRegistration fiducials =
      CollectAndRegisterFiducials(session, terminal, options, fixed);

  terminal.Step(Cat("sweep the tip of ", o.tool,
                    " slowly over the surface of the anatomy, touching the skin all the way, "
                    "covering as much of it as you can"));
  const std::string tip_frame = Cat(o.tool, "Tip");
  const server::CommandReply stop =
      session.Capture(Cat("<Command Name=\"StartCapture\" Kind=\"surface\" Tool=\"",
                          XmlEscaped(tip_frame), "\" Reference=\"", XmlEscaped(o.reference),
                          "\" Poses=\"", std::to_string(options.surface_points), "\" SpacingMm=\"",
                          FormatShortest(options.spacing_mm), "\"/>"),
                      terminal, "surface points");
  if (!stop.result) {
    return Conclude(terminal, false, Cat("the server refused the surface capture: ", stop.message),
                    "", nullptr);
  }
  const std::vector<Eigen::Vector3d> points = PointListField(stop, "Points");
  const registration::CombinedRegistrationResult combined =
      registration::RegisterFiducialsAndSurface(fiducials.moving, fiducials.fixed, points, surface);
  const double limit_mm = options.accept_rms_mm.value_or(kDefaultAcceptRmsMm);
  terminal.Step("the result");
  std::ostringstream text;
  text << "  " << points.size() << " surface points onto " << options.surface_mesh << " ("
       << mesh.triangles.size() << " triangles)\n"
       << "  ICP: " << (combined.icp.converged ? "converged" : "NOT CONVERGED") << " after "
       << combined.icp.iterations << " iterations, " << combined.icp.inlier_count << " of "
       << points.size() << " points inliers, surface RMS " << Fixed(combined.icp.rms_mm)
       << " mm (limit " << Fixed(limit_mm) << " mm)\n"
       << "  fiducials moved by the surface at most " << Fixed(combined.max_fiducial_movement_mm)
       << " mm: " << combined.message << "\n"
       << "  paired-point FRE " << Fixed(fiducials.paired.fre_mm) << " mm; predicted TRE at "
       << fiducials.target_names.front() << " " << Fixed(fiducials.predicted_tre_mm.front())
       << " mm RMS (fiducials alone)\n"
       << "  " << name << " (row-major): " << FormatRowMajor(combined.moving_to_fixed.matrix());
  terminal.Say(text.str());

  std::string why_not;
  if (fiducials.ambiguous) {
    why_not = Cat("the automatic correspondence is ambiguous (", fiducials.ambiguity, ")");
  } else if (!combined.accepted) {
    why_not = Cat("the surface registration is not trusted: ", combined.message);
  } else if (combined.icp.rms_mm > limit_mm) {
    why_not = Cat("surface RMS ", Fixed(combined.icp.rms_mm), " mm is over the limit of ",
                  Fixed(limit_mm), " mm");
  }
  return Conclude(terminal, why_not.empty(), why_not,
                  Cat("accept this registration as the new ", name, "?"),
                  [&] { SaveRegistration(session, terminal, name, combined.moving_to_fixed); });
}

}  // namespace ostnav::wizards
