#pragma once
// `ostnav-calibrate hmd`: the SPAAM eye calibration wizard.
//
// Per eye, a crosshair is shown at a sequence of screen positions spread over the display, each
// with a depth to hold the stylus tip at (near and far: spread in depth is what makes the solve
// well-posed). The user holds the tip inside the crosshair and confirms: Enter on the terminal,
// the space key in the window, or hands-free by holding the tip still for --hold-s (the tip in
// the HMD frame, calibration/landmark_detector.h with no shaft sweep). A confirmation is taken
// only while the tip transform (StylusTipToHMD from ostnav-server) is OK and fresh; otherwise it
// is refused with the reason and the crosshair stays. After the last alignment the eye is solved
// (normalised DLT + Ceres, calibration/spaam.h), its RMS and per-alignment residuals printed and
// outliers flagged (and taken again with --redo-outliers); a degenerate set (too few, one
// depth, collinear) is refused with the reason and nothing is written. Both eyes go into one
// versioned file (calibration/spaam_eyes.h), written atomically with the previous one kept.
//
// --simulate replaces the server and the user: a virtual eye (a pinhole rigidly fixed to the HMD
// frame, SimulatedHmdEyes) and the simulated user of calibration/spaam_session.h, with pointing
// noise, make the alignments through the same wizard loop.

#include "calibration/spaam.h"
#include "calibration/spaam_session.h"

#include <filesystem>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ostnav::tools {

// A wrong command line (the caller prints the usage).
class HmdWizardUsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct HmdWizardSimulation {
  double pointing_noise_px = 2.0;
  double depth_jitter_fraction = 0.1;
  unsigned seed = 1;
  // Every k-th alignment's first confirmation happens while the tip is MISSING (0: never), so a
  // simulated session exercises the refusal.
  int missing_every = 0;
  // Targets (0-based) whose first alignment misses the crosshair by 25 px: outliers, for
  // --redo-outliers to take again.
  std::vector<int> botched_targets;
};

struct HmdWizardOptions {
  std::string host = "127.0.0.1";
  int port = 18944;
  std::vector<std::string> eyes = {"left", "right"};
  int alignments = 20;
  int width = 1280;  // display pixels per eye
  int height = 720;
  std::vector<double> depths_mm = {250.0, 400.0, 550.0};
  std::string tip_transform = "StylusTipToHMD";
  // Shown live as what the tracker sees (not needed for the alignments).
  std::vector<std::string> visibility_transforms = {"StylusToTracker", "HMDToTracker"};
  double max_tip_age_s = 0.25;  // an older tip is stale: MISSING
  double hold_s = 1.0;          // hands-free: still this long (0: off)
  double hold_tolerance_mm = 1.5;
  double min_depth_ratio = 1.6;  // farthest over nearest alignment depth (calibration/spaam.h)
  bool redo_outliers = false;
  std::filesystem::path out = "hmd-eyes.json";
  bool offscreen = false;  // render to a hidden window (Xvfb when there is no display)
  bool headless = false;   // no rendering at all: the terminal only
  std::optional<std::filesystem::path> snapshot_dir;  // a PNG per alignment screen
  double timeout_s = 0;  // give up (RefusedInput) after this long without finishing; 0 = never
  std::optional<HmdWizardSimulation> simulate;
};

struct HmdWizardEyeResult {
  std::string eye;
  std::vector<SpaamAlignment> alignments;
  SpaamResult result;
  int refused = 0;  // confirmations refused (tip not tracked)
};

struct HmdWizardResult {
  std::vector<HmdWizardEyeResult> eyes;
  std::filesystem::path saved;
  std::optional<std::filesystem::path> previous_kept;
};

// The virtual eyes of --simulate for a display of width x height: an HMD marker above and in
// front of the eyes, a little rotated, eyes 64 mm apart. "left" or "right".
SimulatedEye SimulatedHmdEye(const std::string& eye, int width, int height);

// Runs the wizard, printing progress and results to `out`. Throws RefusedInput (nothing written)
// when an eye cannot be solved trustworthily or the session is given up; std::runtime_error for
// other failures (no display, a server that never answers within timeout_s, a file).
HmdWizardResult RunHmdWizard(const HmdWizardOptions& options, std::ostream& out);

// The command line after `hmd`; throws HmdWizardUsageError.
HmdWizardOptions ParseHmdWizardArguments(const std::vector<std::string>& args);
// The usage lines of `ostnav-calibrate hmd`.
extern const char* const kHmdWizardUsage;

}  // namespace ostnav::tools
