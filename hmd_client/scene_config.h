#pragma once
// The scene file of the HMD client (configs/demo-scene.json is the example): where the server is,
// how the eyes project, which transforms place the scene, and what to draw.
//
// Frames. The renderer draws in the HMD frame (the HMD's tracked marker, the frame of the eye
// calibration). Models and the plan are given in the Image frame (the pre-operative image); the
// instrument in its tip frame (PLUS's StylusTip: origin at the tip, +Z pointing forward out of
// the tip, -Z towards the markers). The client keeps every transform in a TransformRepository:
// live ones from the server (each with a maximum age after which it is MISSING) and static ones
// from this file (the registration ImageToReference, or a fixed HMD pose for a monitor-like view),
// and asks it for ImageToHMD and StylusTipToImage at each frame.
//
// Placement: "frame_chain" composes ImageToHMD through the repository; "b2" places the models as
// seed system S1 does, with the compensation transform B2 (calibration/hmd_compensation.h) from
// the HMD and patient poses at the first complete frame and now. Both give the same picture.
//
// Every field is checked when the file is read; errors name the file, the field and the reason.

#include "core/rigid_transform.h"
#include "hmd_client/eye_projection.h"
#include "hmd_client/pose_predictor.h"
#include "hmd_client/stereo_renderer.h"

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ostnav::hmd {

struct ServerConfig {
  std::string host = "127.0.0.1";
  int port = 18944;
};

// How the two eyes reach the HMD's displays (hmd_client/display_output.h):
//   side_by_side    one window, the left eye in its left half (most HMDs take this as one display)
//   window_per_eye  one window per eye (an HMD seen as two monitors: "monitor", "right_monitor")
//   quad_buffer     one window with OpenGL's left and right back buffers, where the driver offers
//                   it (GLFW_STEREO); otherwise side_by_side, with a log line saying so
enum class DisplayMode { kSideBySide, kWindowPerEye, kQuadBuffer };
const char* ToString(DisplayMode mode);

struct DisplayConfig {
  DisplayMode mode = DisplayMode::kSideBySide;
  bool fullscreen = false;
  int monitor = 0;        // full screen: the monitor of the (left eye's) window
  int right_monitor = 1;  // full screen, window_per_eye: the right eye's monitor
  bool vsync = true;
  int window_width = 1280;  // windowed size; the image is scaled into it
  int window_height = 512;
};

// Either a SPAAM matrix per eye (calibrated) or intrinsics with an interpupillary distance.
struct EyesConfig {
  int width = 1280;  // display pixels per eye
  int height = 1024;
  double near_mm = 50;
  double far_mm = 5000;
  // Uncalibrated model: the same intrinsics for both eyes, displaced by +-ipd/2 along x of the
  // cyclopean eye frame (vision convention: x right, y down, z forward).
  EyeIntrinsics intrinsics;
  double ipd_mm = 64;
  Rigid3 hmd_to_cyclopean_eye = Rigid3::Identity();
  // Calibrated model (takes precedence): 3x4 SPAAM matrices HMD -> pixels.
  std::optional<SpaamMatrix> spaam_left;
  std::optional<SpaamMatrix> spaam_right;
  Eigen::Vector3d point_in_front_in_hmd{0, 0, 500};  // chooses the sign of each SPAAM matrix
};

struct FramesConfig {
  std::string hmd = "HMD";
  std::string image = "Image";
  std::string patient = "Reference";  // the patient's reference frame (S1's frame 2)
  std::string tracker = "Tracker";
};

enum class Placement { kFrameChain, kB2 };

// Latency compensation: every live pose is predicted to the time its frame is expected on the
// display, now + display_latency_s (hmd_client/frame_pipeline.h). "off" shows the newest sample.
struct PredictionConfig {
  PosePredictorOptions::Method method = PosePredictorOptions::Method::kConstantVelocity;
  double display_latency_s = 0.02;  // frame start -> photons (render, swap, scan-out)
};
const char* ToString(PosePredictorOptions::Method method);

struct LiveTransformConfig {
  std::string name;        // FromToTo as the server publishes it
  double max_age_s = 0.2;  // older than this at display time: MISSING
};

struct StaticTransformConfig {
  std::string name;
  Rigid3 transform = Rigid3::Identity();
};

struct ShapeConfig {
  std::string type;  // "sphere" or "box"
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius_mm = 10;                // sphere
  Eigen::Vector3d size_mm{10, 10, 10};  // box
};

struct ModelConfig {
  std::string name;
  std::optional<std::filesystem::path>
      file;                          // STL, OBJ, PLY, VTP, VTK (registration/triangle_mesh.h)
  std::optional<ShapeConfig> shape;  // or a simple shape
  Eigen::Vector3f colour{1, 1, 1};   // 0..1
  float opacity = 1;
  bool visible = true;
};

struct PlanConfig {
  Eigen::Vector3d entry_in_image = Eigen::Vector3d::Zero();
  Eigen::Vector3d target_in_image = Eigen::Vector3d::UnitZ();
  bool tube = true;  // false: a one-pixel line
  double radius_mm = 1.0;
  double marker_radius_mm = 2.5;  // entry and target spheres
  Eigen::Vector3f colour{0, 1, 1};
  Eigen::Vector3f target_colour{1, 0, 1};
};

struct InstrumentConfig {
  std::string name = "Stylus";
  std::string tip_frame = "StylusTip";
  double length_mm = 120;
  double radius_mm = 1.5;
  Eigen::Vector3f colour{1, 1, 0};
};

// The uncertainty halo: a ring at the tip and at the target whose radius is the 95 % bound of the
// predicted target registration error there.
struct UncertaintyConfig {
  bool show = true;
  // The registration's predicted TRE at the target (RMS, mm), when the tracked poses carry no
  // covariance of their own; 0 = unknown.
  double registration_tre_rms_mm = 0;
};

struct SceneConfig {
  ServerConfig server;
  DisplayConfig display;
  EyesConfig eyes;
  FramesConfig frames;
  Placement placement = Placement::kFrameChain;
  Rigid3 vcs_to_hmd = Rigid3::Identity();  // S1's R, for the b2 placement
  std::vector<LiveTransformConfig> live;
  std::vector<StaticTransformConfig> statics;
  std::vector<ModelConfig> models;
  std::optional<PlanConfig> plan;
  std::optional<InstrumentConfig> instrument;
  UncertaintyConfig uncertainty;
  PredictionConfig prediction;
};

// Reads and checks a scene file. Throws ConfigError (file, field, reason). Model files are
// resolved against the scene file's folder but not read here.
SceneConfig LoadSceneConfig(const std::filesystem::path& file);
SceneConfig ParseSceneConfig(std::string_view text, const std::filesystem::path& file);

// The OpenGL matrices of both eyes. Throws GeometryError if the calibration is not usable.
EyePair EyesFromConfig(const EyesConfig& eyes);

}  // namespace ostnav::hmd
