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
//
// A relative .rom or geometry path is looked up beside the scenario file first, then in the
// shared NDI tool definitions (NdiToolDefinitionsDir()).

#include "core/rigid_transform.h"
#include "ndi/tool_geometry.h"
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

struct Scenario {
  TrackerModel tracker = VicraModel();
  Rigid3 tracker_to_room = Rigid3::Identity();
  std::vector<SimulatedTool> tools;
  FaultInjection faults;
  std::uint64_t seed = 1;

  // The true pose of tool `index` at scenario time t (seconds): inverse(TrackerToRoom) *
  // ToolToRoom(t).
  Rigid3 ToolToTracker(std::size_t index, double t) const;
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
