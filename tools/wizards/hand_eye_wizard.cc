// `ostnav-calibrate live hand-eye`: where a camera is in the tracker's frame (CamAToTracker) and
// where the tags sit on a body that carries both markers and tags (ReferenceTagsToReference),
// from pose pairs of that body moved in view of both (calibration/hand_eye.h, AX = YB):
//
//   MarkersToTracker_i * TagsToMarkers = CameraToTracker * TagsToCamera_i
//
// --tracker names the markers' transform (ReferenceToTracker) and --camera the tags' one
// (ReferenceTagsToCamA); the server pairs them at the camera's sample times and keeps only pairs
// where both are OK and the body moved and turned enough (its hand-eye capture). On accept both
// results are saved through the server (AcceptCalibration) as new versions.
#include "core/rigid_transform.h"
#include "core/transform_name.h"
#include "tools/wizards/live_wizards.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace ostnav::wizards {
namespace {

constexpr int kDefaultPoses = 30;
constexpr double kDefaultAcceptRotationDeg = 1.0;
constexpr double kDefaultAcceptTranslationMm = 3.0;

double Largest(const std::vector<double>& values) {
  return values.empty() ? 0.0 : *std::max_element(values.begin(), values.end());
}

// "(x, y, z) mm, rotation (rx, ry, rz) deg" for a rigid transform from its row-major text.
std::string PoseText(const std::string& row_major) {
  const Rigid3 pose = FromMatrix(ParseRowMajor(row_major));
  const Eigen::Vector3d rotation_deg = ToRotationVector(pose.linear()) * 180.0 / M_PI;
  return Cat(PointText(pose.translation()), " mm, rotation vector ", PointText(rotation_deg),
             " deg");
}

}  // namespace

int RunHandEyeWizard(WizardSession& session, WizardTerminal& terminal, const LiveOptions& options) {
  const TransformName tracker = TransformName::Parse(options.hand_eye_tracker);
  const TransformName camera = TransformName::Parse(options.hand_eye_camera);
  const int poses = session.options().poses.value_or(kDefaultPoses);
  terminal.Step(Cat("move ", tracker.from(), " slowly through ", std::to_string(poses),
                    " poses in view of both ", tracker.to(), " and ", camera.to(),
                    ": turn it about different axes (20 degrees or more) and shift it; hold it "
                    "a moment at each pose"));
  const server::CommandReply stop =
      session.Capture(Cat("<Command Name=\"StartCapture\" Kind=\"hand-eye\" Tool=\"",
                          XmlEscaped(tracker.from()), "\" Reference=\"", XmlEscaped(tracker.to()),
                          "\" CameraTool=\"", XmlEscaped(camera.from()), "\" Camera=\"",
                          XmlEscaped(camera.to()), "\" Poses=\"", std::to_string(poses), "\"/>"),
                      terminal, "pose pairs");
  if (!stop.result) {
    return Conclude(terminal, false, Cat("the server refused the hand-eye: ", stop.message), "",
                    nullptr);
  }

  const double rotation_rms_deg = NumberField(stop, "RotationRmsDeg");
  const double translation_rms_mm = NumberField(stop, "TranslationRmsMm");
  const std::vector<double> rotation_residuals = NumberListField(stop, "RotationResidualsDeg");
  const std::vector<double> translation_residuals = NumberListField(stop, "TranslationResidualsMm");
  const double rotation_limit = options.accept_rotation_deg.value_or(kDefaultAcceptRotationDeg);
  const double translation_limit =
      options.accept_translation_mm.value_or(kDefaultAcceptTranslationMm);
  terminal.Step("the result");
  std::ostringstream text;
  text << "  " << stop.Field("TransformName") << ": " << PoseText(stop.Field("Matrix")) << "\n"
       << "  " << stop.Field("SecondTransformName") << ": " << PoseText(stop.Field("SecondMatrix"))
       << "\n"
       << "  pairs: " << stop.Field("Taken") << " taken (" << stop.Field("Redundant")
       << " not new enough, " << stop.Field("Skipped") << " not seen by both), "
       << stop.Field("Inliers") << " of " << stop.Field("Usable") << " inliers; rotation range "
       << Fixed(NumberField(stop, "RotationRangeDeg"), 1) << " deg, axis spread "
       << Fixed(NumberField(stop, "AxisSpreadDeg"), 1) << " deg\n"
       << "  per-pair residuals: rotation max " << Fixed(Largest(rotation_residuals)) << " deg, "
       << "translation max " << Fixed(Largest(translation_residuals)) << " mm\n";
  if (!stop.Field("TrackerTimeOffsetMs").empty()) {
    // The pairs were formed with the tracker's samples shifted by this (the capture aligns the
    // two in time); a large one says a device stamps late.
    text << "  time alignment: each camera pose paired with the tracker's "
         << Fixed(NumberField(stop, "TrackerTimeOffsetMs"), 1) << " ms after its stamp"
         << (stop.Field("Refined") == "true" ? "; refined with Ceres" : "") << "\n";
  }
  if (!stop.Field("AlignedSequenceFile").empty()) {
    text << "  the pairs as solved: " << stop.Field("AlignedSequenceFile") << "\n";
  }
  text << "  RMS " << Fixed(rotation_rms_deg) << " deg (limit " << Fixed(rotation_limit)
       << " deg), " << Fixed(translation_rms_mm) << " mm (limit " << Fixed(translation_limit)
       << " mm), quality " << stop.Field("Quality");
  if (!stop.Field("QualityReason").empty()) text << ": " << stop.Field("QualityReason");
  terminal.Say(text.str());

  const bool good = stop.Field("Acceptable") == "true";
  std::string why_not;
  if (!good) {
    why_not = Cat("the hand-eye is poor: ", stop.Field("QualityReason"));
  } else if (rotation_rms_deg > rotation_limit) {
    why_not = Cat("the rotation RMS of ", Fixed(rotation_rms_deg), " deg is over the limit of ",
                  Fixed(rotation_limit), " deg");
  } else if (translation_rms_mm > translation_limit) {
    why_not = Cat("the translation RMS of ", Fixed(translation_rms_mm), " mm is over the limit of ",
                  Fixed(translation_limit), " mm");
  }
  return Conclude(
      terminal, why_not.empty(), why_not,
      Cat("accept this as the new ", stop.Field("TransformName"), " and ",
          stop.Field("SecondTransformName"), "?"),
      [&] {
        const server::CommandReply saved = session.SendOk(R"(<Command Name="AcceptCalibration"/>)");
        terminal.Say(Cat("saved ", saved.Field("TransformName"), " version ",
                         saved.Field("Version"), " in ", saved.Field("File")));
        std::string second = Cat("saved ", saved.Field("SecondTransformName"), " version ",
                                 saved.Field("SecondVersion"), " in ", saved.Field("SecondFile"));
        if (saved.Field("SecondLoaded") != "true") {
          second +=
              " (written for the next configuration; not loaded now, the tags "
              "are already placed through the camera)";
        }
        terminal.Say(second);
      });
}

}  // namespace ostnav::wizards
