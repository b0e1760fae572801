#include "tools/wizards/hmd_wizard.h"

#include "calibration/landmark_detector.h"
#include "calibration/spaam_eyes.h"
#include "core/clock.h"
#include "core/config_reader.h"
#include "core/refused_input.h"
#include "core/rigid_transform.h"
#include "core/timed_pose.h"
#include "hmd_client/eye_projection.h"
#include "hmd_client/gl_window.h"
#include "hmd_client/virtual_display.h"
#include "hmd_client/wizard_screen.h"
#include "igtl/transform_client.h"
#include "tools/cli/options.h"

#include <opencv2/imgcodecs.hpp>

#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <map>
#include <memory>
#include <set>
#include <sstream>

namespace ostnav::tools {
namespace {

namespace fs = std::filesystem;

// ----------------------------------------------------------------------------------------------
// Where the tip is: the live server or the simulated user.

// What the wizard sees at one tick.
struct Observation {
  TimedPose tip_in_hmd;         // StylusTipToHMD; MISSING when stale or never received
  bool new_sample = false;      // a measurement not seen before (feeds the hands-free detector)
  bool user_confirmed = false;  // the simulated user confirms at once
  bool connected = true;
  std::vector<std::string> visibility;  // "StylusToTracker OK", ...
};

class TipSource {
 public:
  virtual ~TipSource() = default;
  // Waits (briefly) for the next measurement while `target` of `eye` is shown; `attempt` counts
  // the confirmations refused for this target so far.
  virtual Observation Next(const std::string& eye, const SpaamTarget& target, int attempt) = 0;
};

class LiveTipSource : public TipSource {
 public:
  explicit LiveTipSource(const HmdWizardOptions& options)
      : options_(options), client_(ClientOptions(options)) {}

  Observation Next(const std::string&, const SpaamTarget&, int) override {
    Observation o;
    o.tip_in_hmd.status = PoseStatus::kMissing;
    std::optional<igtl::LatestTransform> latest =
        client_.WaitForTransform(options_.tip_transform, last_count_, 0.1);
    if (!latest) latest = client_.Latest(options_.tip_transform);  // none new: is it stale?
    const double now = NowSeconds();
    if (latest) {
      o.new_sample = latest->count > last_count_;
      last_count_ = latest->count;
      o.tip_in_hmd.status = latest->StatusAt(now, options_.max_tip_age_s);
      o.tip_in_hmd.timestamp_s = FromIgtlTimestamp(latest->transform.timestamp);
      try {
        o.tip_in_hmd.transform = FromMatrix(latest->transform.from_to_to);
      } catch (const GeometryError&) {
        o.tip_in_hmd.status = PoseStatus::kInvalid;  // not rigid: never taken
      }
    }
    o.connected = client_.connected();
    for (const std::string& name : options_.visibility_transforms) {
      const auto seen = client_.Latest(name);
      o.visibility.push_back(name + " " +
                             std::string(ToString(seen ? seen->StatusAt(now, options_.max_tip_age_s)
                                                       : PoseStatus::kMissing)));
    }
    return o;
  }

 private:
  static igtl::TransformClientOptions ClientOptions(const HmdWizardOptions& options) {
    igtl::TransformClientOptions c;
    c.host = options.host;
    c.port = options.port;
    return c;
  }

  const HmdWizardOptions& options_;
  igtl::TransformClient client_;
  std::uint64_t last_count_ = 0;
};

class SimulatedTipSource : public TipSource {
 public:
  explicit SimulatedTipSource(const HmdWizardOptions& options) : options_(options) {
    const HmdWizardSimulation& sim = *options.simulate;
    SimulatedSpaamUser::Options user;
    user.pointing_noise_px = sim.pointing_noise_px;
    user.depth_jitter_fraction = sim.depth_jitter_fraction;
    unsigned seed = sim.seed;
    for (const char* eye : {"left", "right"}) {
      users_.emplace(eye, SimulatedSpaamUser(SimulatedHmdEye(eye, options.width, options.height),
                                             user, seed++));
    }
  }

  Observation Next(const std::string& eye, const SpaamTarget& target, int attempt) override {
    Observation o;
    o.new_sample = true;
    o.user_confirmed = true;
    o.tip_in_hmd.timestamp_s = NowSeconds();
    const int every = options_.simulate->missing_every;
    const bool hidden = every > 0 && target.index % every == every - 1 && attempt == 0;
    o.tip_in_hmd.status = hidden ? PoseStatus::kMissing : PoseStatus::kOk;
    const std::vector<int>& botched = options_.simulate->botched_targets;
    SpaamTarget aimed = target;
    if (!hidden && taken_[eye].insert(target.index).second &&
        std::find(botched.begin(), botched.end(), target.index) != botched.end()) {
      aimed.pixel.x() += 25.0;  // the user looked beside the crosshair
    }
    o.tip_in_hmd.transform = Rigid3(Eigen::Translation3d(users_.at(eye).Align(aimed)));
    for (const std::string& name : options_.visibility_transforms) {
      o.visibility.push_back(name + (hidden ? " MISSING (simulated)" : " OK (simulated)"));
    }
    return o;
  }

 private:
  const HmdWizardOptions& options_;
  std::map<std::string, SimulatedSpaamUser> users_;
  std::map<std::string, std::set<int>> taken_;  // targets aligned at least once, per eye
};

// ----------------------------------------------------------------------------------------------
// The terminal: Enter confirms, "q" + Enter gives up. Never blocks.

enum class Key { kNone, kConfirm, kQuit };

class Terminal {
 public:
  Key Poll() {
    if (closed_) return Key::kNone;
    pollfd fd{STDIN_FILENO, POLLIN, 0};
    if (::poll(&fd, 1, 0) <= 0 || (fd.revents & (POLLIN | POLLHUP)) == 0) return Key::kNone;
    char buffer[256];
    const ssize_t n = ::read(STDIN_FILENO, buffer, sizeof buffer);
    if (n <= 0) {
      closed_ = true;  // end of input (e.g. /dev/null): confirm by the window or hands-free
      return Key::kNone;
    }
    Key key = Key::kNone;
    for (ssize_t i = 0; i < n; ++i) {
      const char c = buffer[i];
      if (c == 'q' || c == 'Q') quit_pending_ = true;
      if (c == '\n') {
        key = quit_pending_ ? Key::kQuit : Key::kConfirm;
        quit_pending_ = false;
        if (key == Key::kQuit) return key;
      }
    }
    return key;
  }

 private:
  bool closed_ = false;
  bool quit_pending_ = false;
};

// ----------------------------------------------------------------------------------------------
// The screen in the HMD (or a hidden window), when there is one.

class WizardDisplay {
 public:
  explicit WizardDisplay(const HmdWizardOptions& options) {
    hmd::GlWindowOptions w;
    w.title = "ostnav-calibrate hmd";
    w.vsync = !options.offscreen;
    if (options.offscreen) {
      display_ = hmd::VirtualDisplay::StartIfNoDisplay();
      w.visible = false;
      w.width = 64;
      w.height = 64;
    } else {
      w.width = std::min(2 * options.width, 1920);
      w.height = std::max(1, w.width * options.height / (2 * options.width));
    }
    try {
      window_ = std::make_unique<hmd::GlWindow>(w);
    } catch (const hmd::GlWindowError& e) {
      throw std::runtime_error(std::string("no window for the wizard (") + e.what() +
                               "); use --offscreen or --headless");
    }
    visible_ = w.visible;
    renderer_ = std::make_unique<hmd::WizardScreenRenderer>(options.width, options.height);
  }

  // Draws the screen; true once the user asked to close the window.
  bool Show(const hmd::WizardScreen& screen) {
    renderer_->Render(screen);
    if (visible_) {
      renderer_->PresentToWindow(window_->framebuffer_width(), window_->framebuffer_height());
      window_->SwapBuffers();
    }
    return window_->PollCloseRequested();
  }

  // A space key press since the last call (edge, not level).
  bool SpacePressed() {
    const bool down = hmd::SpaceKeyDown(*window_);
    const bool pressed = down && !space_down_;
    space_down_ = down;
    return pressed;
  }

  void Snapshot(const fs::path& file) const {
    fs::create_directories(file.parent_path());
    if (!cv::imwrite(file.string(), renderer_->ReadSideBySide())) {
      throw std::runtime_error("cannot write the snapshot " + file.string());
    }
  }

 private:
  std::unique_ptr<hmd::VirtualDisplay> display_;
  std::unique_ptr<hmd::GlWindow> window_;
  std::unique_ptr<hmd::WizardScreenRenderer> renderer_;
  bool visible_ = false;
  bool space_down_ = false;
};

std::string Fixed(double value, int digits = 1) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << value;
  return s.str();
}

std::string Vec(const Eigen::Vector3d& v) {
  return "(" + Fixed(v.x()) + ", " + Fixed(v.y()) + ", " + Fixed(v.z()) + ")";
}

// ----------------------------------------------------------------------------------------------
// The session of one run: every eye, then the file.

class Wizard {
 public:
  Wizard(const HmdWizardOptions& options, std::ostream& out)
      : options_(options), out_(out), started_s_(NowSeconds()) {
    if (options.simulate) {
      source_ = std::make_unique<SimulatedTipSource>(options);
    } else {
      source_ = std::make_unique<LiveTipSource>(options);
    }
    if (!options.headless) display_ = std::make_unique<WizardDisplay>(options);
  }

  HmdWizardResult Run() {
    HmdWizardResult result;
    for (const std::string& eye : options_.eyes) result.eyes.push_back(CalibrateEye(eye));
    Save(result);
    return result;
  }

 private:
  SpaamSessionOptions SessionOptions() const {
    SpaamSessionOptions s;
    s.width = options_.width;
    s.height = options_.height;
    s.alignments = options_.alignments;
    s.suggested_depths_mm = options_.depths_mm;
    s.solve.min_depth_ratio = options_.min_depth_ratio;
    return s;
  }

  calibration::LandmarkDetector HoldStillDetector() const {
    calibration::LandmarkDetectorOptions d;
    d.detection_time_s = options_.hold_s;
    d.tip_tolerance_mm = options_.hold_tolerance_mm;
    d.min_shaft_sweep_mm = 0;  // the tip is held in the crosshair, not pivoted
    d.min_landmark_separation_mm = 10;
    d.min_samples = 5;
    return calibration::LandmarkDetector(Eigen::Vector3d::Zero(), d);
  }

  HmdWizardEyeResult CalibrateEye(const std::string& eye) {
    SpaamSession session(eye, SessionOptions());  // RefusedInput for fewer than 6
    HmdWizardEyeResult eye_result;
    eye_result.eye = eye;
    out_ << "SPAAM " << eye << " eye: " << session.total() << " alignments on a " << options_.width
         << "x" << options_.height << " display, depths";
    for (double d : options_.depths_mm) out_ << " " << Fixed(d, 0);
    out_ << " mm" << std::endl;
    calibration::LandmarkDetector detector = HoldStillDetector();
    while (const std::optional<SpaamTarget> target = session.CurrentTarget()) {
      const Eigen::Vector3d point = TakeAlignment(eye, *target, session, detector, eye_result);
      session.Accept(point);
    }
    eye_result.result = session.Solve();  // RefusedInput: degenerate, nothing is saved
    PrintSolve(eye, session, eye_result.result);
    if (options_.redo_outliers && eye_result.result.outlier_count > 0) {
      out_ << eye << ": taking the " << eye_result.result.outlier_count
           << " outlier alignment(s) again" << std::endl;
      detector.Reset();  // the new tip lands near the old one: no separation rule against it
      const std::vector<bool> outlier = eye_result.result.outlier;
      for (std::size_t i = 0; i < outlier.size(); ++i) {
        if (!outlier[i]) continue;
        const SpaamTarget target = session.targets()[i];
        session.Replace(static_cast<int>(i),
                        TakeAlignment(eye, target, session, detector, eye_result));
      }
      eye_result.result = session.Solve();
      PrintSolve(eye, session, eye_result.result);
    }
    eye_result.alignments = session.alignments();
    return eye_result;
  }

  // Shows `target` until a confirmation is taken while the tip is OK and fresh; returns the tip
  // in the HMD frame.
  Eigen::Vector3d TakeAlignment(const std::string& eye, const SpaamTarget& target,
                                const SpaamSession& session,
                                calibration::LandmarkDetector& detector,
                                HmdWizardEyeResult& eye_result) {
    int attempt = 0;
    std::string refusal;
    std::string last_visibility;
    while (true) {
      if (options_.timeout_s > 0 && NowSeconds() - started_s_ > options_.timeout_s) {
        throw RefusedInput("gave up after " + Fixed(options_.timeout_s, 0) + " s with " +
                           std::to_string(session.accepted()) + " of " +
                           std::to_string(session.total()) + " alignments of the " + eye +
                           " eye; nothing saved");
      }
      const Observation o = source_->Next(eye, target, attempt);
      std::string visibility = "tip " + std::string(ToString(o.tip_in_hmd.status));
      for (const std::string& v : o.visibility) visibility += ", " + v;
      if (visibility != last_visibility && !options_.simulate) {
        out_ << "  tracking: " << visibility << (o.connected ? "" : " (no connection)")
             << std::endl;
        last_visibility = visibility;
      }
      std::string how;
      std::optional<Eigen::Vector3d> held;
      if (o.user_confirmed) how = "simulated user";
      const Key key = terminal_.Poll();
      if (key == Key::kQuit) throw RefusedInput("stopped by the user; nothing saved");
      if (key == Key::kConfirm) how = "Enter";
      if (display_) {
        if (display_->Show(Screen(eye, target, session, o, visibility, refusal))) {
          throw RefusedInput("the wizard's window was closed; nothing saved");
        }
        if (display_->SpacePressed()) how = "space";
      }
      if (options_.hold_s > 0 && !options_.simulate && o.new_sample) {
        // A pose that is not OK ends the still window, so a hold is only ever of tracked tips.
        if (const auto landmark = detector.Add(o.tip_in_hmd)) {
          held = landmark->position;
          how = "held still " + Fixed(options_.hold_s) + " s";
        }
      }
      if (how.empty()) continue;
      if (!o.tip_in_hmd.ok()) {
        ++eye_result.refused;
        ++attempt;
        refusal = "refused (" + how + "): the stylus tip is " +
                  std::string(ToString(o.tip_in_hmd.status)) + "; not recorded";
        out_ << "  " << eye << " " << session.accepted() + 1 << "/" << session.total() << " "
             << refusal << std::endl;
        continue;
      }
      const Eigen::Vector3d point = held ? *held : o.tip_in_hmd.transform.translation();
      if (display_ && options_.snapshot_dir) {
        char name[64];
        std::snprintf(name, sizeof name, "%s-%02d.png", eye.c_str(), target.index + 1);
        display_->Snapshot(*options_.snapshot_dir / name);
      }
      out_ << "  " << eye << " " << session.accepted() + 1 << "/" << session.total() << " taken ("
           << how << "): crosshair (" << Fixed(target.pixel.x()) << ", " << Fixed(target.pixel.y())
           << ") px, tip " << Vec(point) << " mm in the HMD frame" << std::endl;
      return point;
    }
  }

  hmd::WizardScreen Screen(const std::string& eye, const SpaamTarget& target,
                           const SpaamSession& session, const Observation& o,
                           const std::string& visibility, const std::string& refusal) const {
    hmd::WizardEyeScreen active;
    hmd::Crosshair crosshair;
    crosshair.pixel = target.pixel;
    crosshair.colour = o.tip_in_hmd.ok() ? Eigen::Vector3f(0, 1, 0) : Eigen::Vector3f(1, 0.6f, 0);
    crosshair.arm_px = 30.0 * options_.width / 1280.0;
    crosshair.gap_px = 5.0 * options_.width / 1280.0;
    crosshair.thickness_px = std::max(1.0, 2.0 * options_.width / 1280.0);
    active.crosshair = crosshair;
    active.lines = {
        "SPAAM " + eye + " eye: alignment " + std::to_string(session.accepted() + 1) + " of " +
            std::to_string(session.total()),
        "put the stylus tip in the crosshair, about " + Fixed(target.suggested_depth_mm, 0) +
            " mm away",
        "confirm: Enter, space" +
            (options_.hold_s > 0 ? ", or hold still " + Fixed(options_.hold_s) + " s" : ""),
        visibility};
    if (!o.connected) active.warnings.push_back("NO CONNECTION to the tracking server");
    if (!o.tip_in_hmd.ok()) {
      active.warnings.push_back("STYLUS TIP " + std::string(ToString(o.tip_in_hmd.status)) +
                                ": alignments are not taken");
    }
    if (!refusal.empty()) active.warnings.push_back(refusal);
    hmd::WizardEyeScreen other;
    other.lines = {"calibrating the " + eye + " eye: keep this eye closed"};
    hmd::WizardScreen screen;
    screen.left = eye == "left" ? active : other;
    screen.right = eye == "left" ? other : active;
    return screen;
  }

  void PrintSolve(const std::string& eye, const SpaamSession& session, const SpaamResult& r) {
    out_ << eye << " eye solved from " << r.used_alignments << " alignments: RMS "
         << Fixed(r.rms_px, 2) << " px (DLT " << Fixed(r.dlt_rms_px, 2) << " px"
         << (r.refined ? ", refined" : ", refinement not kept") << "), " << r.outlier_count
         << " outlier(s)" << std::endl;
    out_ << "  #   crosshair (px)      depth (mm)  residual (px)" << std::endl;
    for (std::size_t i = 0; i < r.residual_px.size(); ++i) {
      const Eigen::Vector2d& pixel = session.alignments()[i].pixel;
      out_ << "  " << std::setw(2) << i + 1 << "  (" << std::setw(6) << Fixed(pixel.x()) << ", "
           << std::setw(6) << Fixed(pixel.y()) << ")  " << std::setw(9) << Fixed(r.depth_mm[i], 0)
           << "  " << std::setw(12) << Fixed(r.residual_px[i], 2)
           << (r.outlier[i] ? "  OUTLIER: redo it (--redo-outliers)" : "") << std::endl;
    }
  }

  void Save(HmdWizardResult& result) {
    SpaamEyes file_eyes;
    const bool both = std::count(options_.eyes.begin(), options_.eyes.end(), "left") > 0 &&
                      std::count(options_.eyes.begin(), options_.eyes.end(), "right") > 0;
    if (!both && fs::exists(options_.out)) {
      try {
        file_eyes = LoadSpaamEyes(options_.out);  // keeps the eye not calibrated now
      } catch (const ConfigError& e) {
        throw std::runtime_error(std::string("the existing calibration cannot be read (") +
                                 e.what() + "); move it away or calibrate --eye both");
      }
    }
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int count = 0;
    for (const HmdWizardEyeResult& eye : result.eyes) {
      SpaamCalibration c;
      c.eye = eye.eye;
      c.width = options_.width;
      c.height = options_.height;
      c.matrix = eye.result.matrix;
      c.rms_px = eye.result.rms_px;
      c.alignments = eye.result.used_alignments;
      file_eyes.Set(c);
      for (const SpaamAlignment& a : eye.alignments) {
        sum += a.point_in_hmd;
        ++count;
      }
    }
    // The alignments' centroid is in front of both eyes: it chooses each matrix's sign on load.
    if (count > 0) file_eyes.point_in_front_in_hmd = sum / count;
    result.saved = fs::absolute(options_.out);
    result.previous_kept = SaveSpaamEyes(options_.out, file_eyes);
    out_ << "saved " << (file_eyes.left ? "left " : "") << (file_eyes.right ? "right " : "")
         << "eye calibration to " << result.saved.string();
    if (result.previous_kept)
      out_ << " (previous kept as " << result.previous_kept->string() << ")";
    out_ << std::endl
         << "use it in a scene: \"eyes\": {\"spaam\": {\"file\": \"" << result.saved.string()
         << "\"}, ...}" << std::endl;
  }

  const HmdWizardOptions& options_;
  std::ostream& out_;
  double started_s_;
  std::unique_ptr<TipSource> source_;
  std::unique_ptr<WizardDisplay> display_;
  Terminal terminal_;
};

// ----------------------------------------------------------------------------------------------
// Command line

// The programs' number rules and messages (tools/cli), as this wizard's usage error.
double Number(const std::string& option, const std::string& text) {
  try {
    return cli::ParseNumber(option, text);
  } catch (const cli::UsageError& error) {
    throw HmdWizardUsageError(error.what());
  }
}

int Integer(const std::string& option, const std::string& text, int low, int high) {
  try {
    return static_cast<int>(cli::ParseInteger(option, text, low, high));
  } catch (const cli::UsageError& error) {
    throw HmdWizardUsageError(error.what());
  }
}

}  // namespace

const char* const kHmdWizardUsage =
    R"(  ostnav-calibrate hmd [--server HOST:PORT] [--eye left|right|both] [--alignments 20]
                      [--tip-transform StylusTipToHMD] [--out hmd-eyes.json]
                      [--width 1280 --height 720] [--depths-mm 250,400,550] [--hold-s 1]
                      [--redo-outliers] [--offscreen [--snapshot DIR] | --headless]
                      [--timeout-s S]
                      [--simulate [--pointing-noise-px 2] [--depth-jitter 0.1] [--seed N]
                                  [--simulate-missing-every K]]
      SPAAM eye calibration: a crosshair per eye at screen positions spread over the display;
      hold the stylus tip in it at the depth asked and confirm (Enter, space in the window, or
      hold still --hold-s seconds, 0 = off). Only a tracked, fresh tip is taken. Each eye is
      solved (normalised DLT + Ceres) with its RMS and per-alignment residuals and outliers;
      degenerate sets (too few, one depth, collinear) are refused. Both eyes are saved to one
      versioned file (previous kept), which a scene reads as "eyes": {"spaam": {"file": F}}.
      --simulate: a virtual eye and a simulated user with pointing noise, no server.
)";

SimulatedEye SimulatedHmdEye(const std::string& eye, int width, int height) {
  if (eye != "left" && eye != "right") {
    throw std::invalid_argument("SimulatedHmdEye: eye must be \"left\" or \"right\"");
  }
  EyeIntrinsics k;
  k.fx = 1.33 * width;  // about 41 degrees across
  k.fy = 1.335 * width;
  k.cx = (width - 1) / 2.0 + 7.3;  // off-centre, as real optics are
  k.cy = (height - 1) / 2.0 - 4.1;
  k.width = width;
  k.height = height;
  // The HMD marker above and in front of the eyes, a little rotated.
  const Rigid3 hmd_to_cyclopean_eye =
      FromRotationVector(Eigen::Vector3d(0.05, -0.08, 0.03), Eigen::Vector3d(12, 45, 70));
  const EyeCamera camera = EyeFromIntrinsics(
      k, hmd_to_cyclopean_eye, eye == "left" ? EyeSide::kLeft : EyeSide::kRight, 64.0);
  SimulatedEye simulated;
  simulated.K = k.K();
  simulated.hmd_to_eye = camera.hmd_to_eye;
  return simulated;
}

HmdWizardResult RunHmdWizard(const HmdWizardOptions& options, std::ostream& out) {
  Wizard wizard(options, out);
  return wizard.Run();
}

HmdWizardOptions ParseHmdWizardArguments(const std::vector<std::string>& args) {
  HmdWizardOptions o;
  HmdWizardSimulation sim;
  bool simulate = false;
  bool simulation_option = false;
  std::map<std::string, int> seen;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& name = args[i];
    if (seen[name]++ > 0) throw HmdWizardUsageError(name + " is given twice");
    const auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw HmdWizardUsageError(name + " needs a value");
      return args[++i];
    };
    if (name == "--server") {
      const std::string text = value();
      const std::size_t colon = text.rfind(':');
      if (colon == std::string::npos || colon == 0) {
        throw HmdWizardUsageError("--server wants HOST:PORT, got '" + text + "'");
      }
      o.host = text.substr(0, colon);
      o.port = Integer("--server", text.substr(colon + 1), 1, 65535);
    } else if (name == "--eye") {
      const std::string eye = value();
      if (eye == "both") {
        o.eyes = {"left", "right"};
      } else if (eye == "left" || eye == "right") {
        o.eyes = {eye};
      } else {
        throw HmdWizardUsageError("--eye wants left, right or both, got '" + eye + "'");
      }
    } else if (name == "--alignments") {
      o.alignments = Integer(name, value(), 0, 1000);  // fewer than 6 is refused with the reason
    } else if (name == "--tip-transform") {
      o.tip_transform = value();
    } else if (name == "--out") {
      o.out = value();
    } else if (name == "--width") {
      o.width = Integer(name, value(), 16, 16384);
    } else if (name == "--height") {
      o.height = Integer(name, value(), 16, 16384);
    } else if (name == "--depths-mm") {
      o.depths_mm.clear();
      std::stringstream parts(value());
      for (std::string part; std::getline(parts, part, ',');) {
        const double depth = Number(name, part);
        if (depth <= 0) throw HmdWizardUsageError(name + ": depths must be positive");
        o.depths_mm.push_back(depth);
      }
      if (o.depths_mm.empty()) throw HmdWizardUsageError(name + " needs at least one depth");
    } else if (name == "--hold-s") {
      o.hold_s = Number(name, value());
      if (o.hold_s < 0) throw HmdWizardUsageError("--hold-s must not be negative");
    } else if (name == "--timeout-s") {
      o.timeout_s = Number(name, value());
      if (o.timeout_s < 0) throw HmdWizardUsageError("--timeout-s must not be negative");
    } else if (name == "--redo-outliers") {
      o.redo_outliers = true;
    } else if (name == "--offscreen") {
      o.offscreen = true;
    } else if (name == "--headless") {
      o.headless = true;
    } else if (name == "--snapshot") {
      o.snapshot_dir = fs::path(value());
    } else if (name == "--simulate") {
      simulate = true;
    } else if (name == "--pointing-noise-px") {
      sim.pointing_noise_px = Number(name, value());
      if (sim.pointing_noise_px < 0) throw HmdWizardUsageError(name + " must not be negative");
      simulation_option = true;
    } else if (name == "--depth-jitter") {
      sim.depth_jitter_fraction = Number(name, value());
      if (sim.depth_jitter_fraction < 0 || sim.depth_jitter_fraction >= 1) {
        throw HmdWizardUsageError(name + " must be in [0, 1)");
      }
      simulation_option = true;
    } else if (name == "--seed") {
      sim.seed = static_cast<unsigned>(Integer(name, value(), 0, 2147483647));
      simulation_option = true;
    } else if (name == "--simulate-missing-every") {
      sim.missing_every = Integer(name, value(), 0, 1000);
      simulation_option = true;
    } else {
      throw HmdWizardUsageError("hmd: unknown option or argument '" + name + "'");
    }
  }
  if (simulation_option && !simulate) {
    throw HmdWizardUsageError(
        "--pointing-noise-px, --depth-jitter, --seed and "
        "--simulate-missing-every need --simulate");
  }
  if (o.headless && (o.offscreen || o.snapshot_dir)) {
    throw HmdWizardUsageError("--headless draws nothing: no --offscreen or --snapshot with it");
  }
  if (simulate) o.simulate = sim;
  return o;
}

}  // namespace ostnav::tools
