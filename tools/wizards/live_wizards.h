#pragma once
// `ostnav-calibrate live pivot|axis|points|surface|hand-eye`: terminal wizards that calibrate and
// register through a running ostnav-server (its commands, server/commands/command_handler.h). Each
// says what to do next, shows the tools' visibility and the capture's progress (only poses that add
// information count: the server's novelty filter), shows the result and its quality against the
// acceptance limit, and asks accept/reject. On accept the server saves a new version
// (AcceptCalibration for pivot and axis, SetRegistration for points and surface); on reject, or
// a result over the limit, nothing is sent and nothing is overwritten.
//
//   pivot    the tip offset, StylusTipToStylus            (pivot_wizard.cc)
//   axis     the shaft direction, StylusTipToStylus       (axis_wizard.cc)
//   points   fiducials touched hands-free (the tip held still in each divot while the shaft
//            pivots), paired by name or matched automatically, ReferenceToImage (points_wizard.cc)
//   surface  the same fiducials, then tip points swept over the anatomy and ICP onto its mesh
//            from the paired-point result, with the fiducials kept in the problem (S1's combined
//            registration), ReferenceToImage                                  (surface_wizard.cc)
//   hand-eye a body with markers and tags moved in view of the tracker and a camera: pose pairs
//            (--tracker ReferenceToTracker, --camera ReferenceTagsToCamA), AX = YB, saves
//            CamAToTracker and ReferenceTagsToReference                      (hand_eye_wizard.cc)
//   camera   a calibration board shown to one of the server's cameras at new tilts and in new
//            image regions (the server captures from its own camera device): intrinsics and
//            distortion, RMS and per-view errors; saves the camera's intrinsics file
//            (camera_wizard.cc)
//
// Exit codes: 0 accepted and saved; 1 an error (command line, file, server unreachable or
// refusing a command); 2 the result cannot be accepted (refused capture, poor quality, over the
// limit, ambiguous correspondence): nothing saved; 3 rejected by the user (or --no): nothing
// saved.

#include "registration/point_csv.h"
#include "tools/wizards/wizard_session.h"
#include "tools/wizards/wizard_terminal.h"

#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace ostnav::wizards {

inline constexpr int kSaved = 0;
inline constexpr int kError = 1;
inline constexpr int kNotAcceptable = 2;
inline constexpr int kRejected = 3;

extern const char* const kLiveUsage;

struct LiveOptions {
  WizardOptions session;
  Answer answer = Answer::kAsk;
  // A scripted session (tools/demo.sh): the capture starts when the stream reaches scenario time
  // start_at_scenario_s, the scenario's time 0 being scenario_zero_unix_s (Unix s).
  std::optional<double> scenario_zero_unix_s;
  std::optional<double> start_at_scenario_s;
  std::optional<double> accept_rms_mm;      // pivot RMS, points FRE, surface ICP RMS
  std::optional<double> accept_wobble_deg;  // axis wobble RMS
  // points and surface:
  std::string fixed_csv;              // fiducials in the image frame (names optional)
  std::string targets_csv;            // targets in the image frame for predicted TRE
  std::optional<double> fle_mm;       // fiducial localisation error; else from FRE
  std::string image_frame = "Image";  // the registration is <Reference>To<image_frame>
  bool auto_match = false;            // match named fiducials automatically too
  // The landmark rule of the fiducial capture ("plus", "filtered": calibration/
  // landmark_detector.h); empty: the server's default (PLUS's).
  std::string landmark_rule;
  // surface:
  std::string surface_mesh;  // STL (or OBJ, PLY, VTP, VTK) in the image frame
  int surface_points = 300;
  double spacing_mm = 2.0;
  // hand-eye: the markers' transform in the tracker and the tags' in the camera, and the limits
  // of the residual RMS.
  std::string hand_eye_tracker = "ReferenceToTracker";
  std::string hand_eye_camera;
  std::optional<double> accept_rotation_deg;
  std::optional<double> accept_translation_mm;
  // camera: the camera device, the board (calibration/calibration_board.h's text), how many
  // views, and the limit of the RMS reprojection error.
  std::string camera_device;
  std::string board;
  std::optional<int> views;
  std::optional<double> accept_rms_px;
};

// Parses the arguments after `live` (the kind first; the options of each kind declared with
// tools/cli, so errors name the option). Throws WizardUsageError, or RefusedInput for a camera
// board or view count the calibration cannot use.
class WizardUsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
LiveOptions ParseLiveArguments(const std::vector<std::string>& args, std::string* kind);

// Runs `ostnav-calibrate live <args>`: parses, connects, runs the wizard; returns the exit code.
// Errors are printed on `err`.
int RunLiveWizard(const std::vector<std::string>& args, std::istream& in, std::ostream& out,
                  std::ostream& err);

// The wizards, on a connected session.
int RunPivotWizard(WizardSession& session, WizardTerminal& terminal, const LiveOptions& options);
int RunAxisWizard(WizardSession& session, WizardTerminal& terminal, const LiveOptions& options);
int RunPointsWizard(WizardSession& session, WizardTerminal& terminal, const LiveOptions& options);
int RunSurfaceWizard(WizardSession& session, WizardTerminal& terminal, const LiveOptions& options);
int RunHandEyeWizard(WizardSession& session, WizardTerminal& terminal, const LiveOptions& options);
int RunCameraWizard(WizardSession& session, WizardTerminal& terminal, const LiveOptions& options);

// The last step every wizard shares: a result that is not acceptable is said so (why) and
// nothing is saved (kNotAcceptable); otherwise the user is asked, and `save` runs only on yes
// (kSaved), else kRejected.
int Conclude(WizardTerminal& terminal, bool acceptable, const std::string& why_not,
             const std::string& question, const std::function<void()>& save);

// Text for an XML attribute value (& < > " escaped).
std::string XmlEscaped(const std::string& text);
// "(x, y, z)" with 2 decimals.
std::string PointText(const Eigen::Vector3d& point);

}  // namespace ostnav::wizards
