#pragma once
// A scenario of the virtual operating room for the simulated NDI tracker: which tracker it is
// and where it stands, which tools are in the room (their marker geometry, from an NDI .rom or
// our JSON definition), how each moves, when each is hidden from the cameras, how noisy the
// markers are, and which faults the link suffers. Read from JSON with core/config_reader.h:
//
//   {
//     "tracker": {"model": "vicra",              vicra | spectra | vega
//                 "frame_rate_hz": 60,           optional (Vega: 60-250)
//                 "noise_rms_mm": 0.25,          optional: 3D RMS per marker (model default)
//                 "pose": {...}},                optional TrackerToRoom (default identity)
//     "seed": 7,                                 optional: marker noise and faults replay
//     "tools": [{"name": "Stylus",               names the truth transform StylusToTracker
//                "rom": "8700340.rom",           or "geometry": "stylus.json" (one of the two)
//                "motion": {"type": "static", "pose": {...}},
//                "dropouts": [[2.0, 3.5]],       optional: [start_s, end_s) hidden intervals
//                "disabled": [[1.0, 2.0]]}],     optional: intervals its handle reports DISABLED
//     "cameras": [...],                          optional: simulated cameras (below)
//     "tag_bodies": [...],                       optional: AprilTags on tools (below)
//     "boards": [...],                           optional: calibration boards on tools (below)
//     "faults": {"bad_crc_fraction": 0.1,        optional, of TX/BX replies
//                "truncated_fraction": 0.05,     optional, of TX/BX replies
//                "stall": {"at_s": 5, "seconds": 2},
//                "close": {"at_s": 8, "seconds": 1}}
//   }
//
// A pose is {"translation_mm": [x, y, z], "rotation_vector_deg": [rx, ry, rz]} (axis times angle,
// degrees at the edge). Motions are given in the room frame (ToolToRoom); with the default
// tracker pose the room frame is the tracker frame (the volume lies along -z). Motion types:
//   static       {"pose"}
//   pivot        {"pose", "tip_mm", "cone_half_angle_deg", "period_s", "spin_deg"?}
//   spin         {"pose", "tip_mm", "shaft", "spin_deg", "period_s"}
//   sweep        {"from", "to", "period_s"}
//   touch_points {"points_mm": [[x,y,z]...], "tip_mm", "pose" (its rotation), "move_s", "dwell_s"}
//   head_like    {"pose", "amplitude_mm", "amplitude_deg", "seed"?}
//   recorded     {"file": "x.igs.mha", "transform": "StylusToTracker"} (OK frames only)
//   touch_tour   {"tip_mm", "stops": [{"point_mm", "shaft", "dwell_s", "rock_deg"?}], "move_s",
//                 "start_s"?, "lift_mm"?, "loop"?} (sim/touch_tour.h: holes touched in turn)
//   phases       {"phases": [{"duration_s": 12, "motion": {...}}, ...]}: one motion after
//                another, each on its own clock; the last goes on after its duration (a scripted
//                session: configs/sim/demo-session.json)
//
// A relative .rom or geometry path is looked up beside the scenario file first, then in the
// shared NDI tool definitions (NdiToolDefinitionsDir()).
//
// Cameras and tags. A tool with neither "rom" nor "geometry" is camera-only: the NDI device does
// not know it (it is not in `tools`), only the cameras see its tags. Each camera:
//   {"name": "CamA", "pose": {...},              CameraToRoom; the camera frame is OpenCV's
//                                                (x right, y down, z forward, mm)
//    "width": 1280, "height": 720, "fx": 1000, "fy": 1000, "cx": 639.5, "cy": 359.5,
//    "distortion": [k1, k2, p1, p2, k3],         optional, OpenCV's order (default none)
//    "rate_hz": 15, "igtl_port": 18950,          frames per second; OpenIGTLink IMAGE port
//    "blur_px": 0.8, "noise_grey": 2, "exposure": 1.0,          optional (these defaults)
//    "occluders": [{"rect_px": [x0, y0, x1, y1], "reflectance": 0.35,   optional
//                   "during": [[start_s, end_s]]}]}              optional: default always
// and each tag body, a core/tag_layout.h file carried by a tool (camera-only or not):
//   {"tool": "Reference", "layout": "reference-tags.json",
//    "tags_to_tool": {...}}                      optional pose: the layout's frame in the tool's
// Layout paths are relative to the scenario file. All layouts use one tag family.
//
// Calibration boards (for the camera calibration wizard), each carried by a tool (camera-only
// usually, moved by its motion):
//   {"tool": "Board", "board": "chessboard:9x6:25",   calibration/calibration_board.h's text
//    "board_to_tool": {...}}                     optional pose: the board frame in the tool's
// A camera of a scenario with a board shows the first board (sim/camera/board_renderer.h) and
// no tags: a scenario has "boards" or "tag_bodies", not both.

#include "calibration/calibration_board.h"
#include "core/rigid_transform.h"
#include "core/tag_layout.h"
#include "ndi/tool_geometry.h"
#include "sim/camera/sim_camera.h"
#include "sim/camera/tag_renderer.h"
#include "sim/motion.h"
#include "sim/tracker_model.h"

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ostnav::sim {

struct TimeInterval {
  double start_s = 0;
  double end_s = 0;
  bool Contains(double t) const { return t >= start_s && t < end_s; }
};

struct SimulatedTool {
  std::string name;  // "Stylus": the truth transform is StylusToTracker
  ndi::ToolGeometry geometry;
  std::shared_ptr<const Motion> motion;  // ToolToRoom over scenario time
  std::vector<TimeInterval> dropouts;    // line of sight lost (reported MISSING)
  std::vector<TimeInterval> disabled;    // the device reports its enabled handle DISABLED

  bool HiddenAt(double t) const;
  bool DisabledAt(double t) const;
};

// Faults of the link, applied by the device (replies) and the server (stall, close).
struct FaultInjection {
  double bad_crc_fraction = 0;        // of TX/BX replies, whose CRC is corrupted
  double truncated_fraction = 0;      // of TX/BX replies, cut to half their length
  std::optional<TimeInterval> stall;  // the device answers nothing during it (input queues up)
  // The connection is closed at start_s (TCP: the socket is closed and new clients accepted
  // after end_s; pty: everything received until end_s is dropped unanswered, as with a pulled
  // cable, since a pty cannot be hung up from the master).
  std::optional<TimeInterval> close;
};

// Something between a camera and the tags, as a pixel rectangle, during some intervals (always
// when `during` is empty).
struct ScenarioOccluder {
  Occluder rect;
  std::vector<TimeInterval> during;
  bool ActiveAt(double t) const;
};

struct ScenarioCamera {
  std::string name;  // "CamA": the truth transforms are <Tool>ToCamA, CamAToTracker
  Rigid3 camera_to_room = Rigid3::Identity();
  SimCamera intrinsics;
  double rate_hz = 15;
  int igtl_port = 18950;
  double blur_px = 0.8;
  double noise_grey = 2;
  double exposure = 1.0;
  std::vector<ScenarioOccluder> occluders;
};

// Tags carried by a tool: the layout's tags, placed in the tool frame by tags_to_tool.
struct ScenarioTagBody {
  std::string tool;  // a tool of `tools` or `camera_only_tools`
  TagLayout layout;
  Rigid3 tags_to_tool = Rigid3::Identity();  // the layout's frame in the tool's frame
};

// A calibration board carried by a tool.
struct ScenarioBoard {
  std::string tool;  // a tool of `tools` or `camera_only_tools`
  calibration::BoardSpec board;
  Rigid3 board_to_tool = Rigid3::Identity();  // the board frame in the tool's frame
};

struct Scenario {
  TrackerModel tracker = VicraModel();
  Rigid3 tracker_to_room = Rigid3::Identity();
  std::vector<SimulatedTool> tools;  // the tools the NDI device tracks
  FaultInjection faults;
  std::uint64_t seed = 1;
  // Tools only the cameras see (no marker geometry; their dropouts and disabled are unused).
  std::vector<SimulatedTool> camera_only_tools;
  std::vector<ScenarioCamera> cameras;
  std::vector<ScenarioTagBody> tag_bodies;
  std::vector<ScenarioBoard> boards;

  // The true pose of tool `index` at scenario time t (seconds): inverse(TrackerToRoom) *
  // ToolToRoom(t).
  Rigid3 ToolToTracker(std::size_t index, double t) const;
  // ToolToRoom(t) of any tool, NDI-tracked or camera-only, by name. Throws std::out_of_range
  // for an unknown name.
  Rigid3 ToolToRoom(std::string_view name, double t) const;
  // The static pose of camera `index` in the tracker frame: inverse(TrackerToRoom) *
  // CameraToRoom.
  Rigid3 CameraToTracker(std::size_t index) const;
};

// The default scene: a Vicra, an 8700339 reference frame (static, 0.9 m in front of the
// tracker) and an 8700340 stylus beside it moving a little (head-like motion of a few mm and
// degrees), both in the measurement volume; .rom files from NdiToolDefinitionsDir(). Throws
// ndi::ToolDefinitionError if the .rom files cannot be read.
Scenario DefaultScenario();

// Reads a scenario file. Throws ConfigError (file, field, reason) for a bad file, and for a tool
// definition that cannot be read (ndi::ToolDefinitionError's message as the reason).
Scenario LoadScenario(const std::filesystem::path& file);
// The same for text in memory; `file` names it and relative paths resolve against its folder.
Scenario ParseScenario(std::string_view text, const std::filesystem::path& file);

// Where the real NDI .rom files are: $OSTNAV_SHARED_DIR/data/plus/NdiToolDefinitions if that
// variable is set, else the shared folder beside the source tree (fixed at build time).
std::filesystem::path NdiToolDefinitionsDir();

}  // namespace ostnav::sim
