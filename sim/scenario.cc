#include "sim/scenario.h"

#include "core/config_reader.h"
#include "core/sequence_file.h"
#include "ndi/rom_file.h"
#include "ndi/tool_geometry_json.h"
#include "sim/touch_tour.h"

#include <cstdlib>
#include <set>
#include <stdexcept>

#ifndef OSTNAV_SIM_SHARED_DIR
#define OSTNAV_SIM_SHARED_DIR "../shared"
#endif

namespace ostnav::sim {

bool SimulatedTool::HiddenAt(double t) const {
  for (const TimeInterval& dropout : dropouts) {
    if (dropout.Contains(t)) return true;
  }
  return false;
}

bool SimulatedTool::DisabledAt(double t) const {
  for (const TimeInterval& interval : disabled) {
    if (interval.Contains(t)) return true;
  }
  return false;
}

Rigid3 Scenario::ToolToTracker(std::size_t index, double t) const {
  return tracker_to_room.inverse() * tools.at(index).motion->ToolToTracker(t);
}

Rigid3 Scenario::ToolToRoom(std::string_view name, double t) const {
  for (const std::vector<SimulatedTool>* list : {&tools, &camera_only_tools}) {
    for (const SimulatedTool& tool : *list) {
      if (tool.name == name) return tool.motion->ToolToTracker(t);  // the motion is ToolToRoom
    }
  }
  throw std::out_of_range("the scenario has no tool named " + std::string(name));
}

Rigid3 Scenario::CameraToTracker(std::size_t index) const {
  return tracker_to_room.inverse() * cameras.at(index).camera_to_room;
}

bool ScenarioOccluder::ActiveAt(double t) const {
  if (during.empty()) return true;
  for (const TimeInterval& interval : during) {
    if (interval.Contains(t)) return true;
  }
  return false;
}

std::filesystem::path NdiToolDefinitionsDir() {
  const char* shared = std::getenv("OSTNAV_SHARED_DIR");
  const std::filesystem::path base = shared && *shared ? shared : OSTNAV_SIM_SHARED_DIR;
  return base / "data" / "plus" / "NdiToolDefinitions";
}

namespace {

Eigen::Vector3d Vector3(const ConfigNode& node, std::string_view key) {
  const std::vector<double> values = node.Required<std::vector<double>>(key);
  if (values.size() != 3) node.FailAt(key, "expected 3 numbers [x, y, z]");
  return {values[0], values[1], values[2]};
}

Rigid3 Pose(const ConfigNode& parent, std::string_view key) {
  const ConfigNode node = parent.Required<ConfigNode>(key);
  const Eigen::Vector3d translation = Vector3(node, "translation_mm");
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();
  if (node.Has("rotation_vector_deg")) rotation_deg = Vector3(node, "rotation_vector_deg");
  node.RejectUnknownKeys();
  return FromRotationVector(rotation_deg * (3.14159265358979323846 / 180.0), translation);
}

std::unique_ptr<Motion> RecordedMotion(const ConfigNode& node) {
  const std::filesystem::path file = node.ResolvePath(node.Required<std::string>("file"));
  const std::string transform = node.Required<std::string>("transform", NotEmpty());
  Sequence sequence;
  try {
    sequence = ReadSequenceFile(file);
  } catch (const std::exception& e) {
    node.FailAt("file", e.what());
  }
  std::vector<double> times;
  std::vector<Rigid3> poses;
  for (std::size_t i = 0; i < sequence.frames.size(); ++i) {
    const std::optional<Rigid3> pose = sequence.OkTransform(i, transform);
    if (!pose) continue;
    const double t = sequence.frames[i].timestamp_s;
    if (!times.empty() && t <= times.back()) continue;  // keep times increasing
    times.push_back(t);
    poses.push_back(*pose);
  }
  if (poses.empty()) node.FailAt("transform", "no OK frame of " + transform + " in the file");
  const double first = times.front();
  for (double& t : times) t -= first;  // the recording starts with the scenario
  return MakeRecorded(std::move(times), std::move(poses));
}

// A touch tour (sim/touch_tour.h): the stylus going round holes.
std::unique_ptr<Motion> TouchTourMotion(const ConfigNode& node) {
  std::vector<TourStop> stops;
  for (const ConfigNode& item : node.Required<std::vector<ConfigNode>>("stops")) {
    TourStop stop;
    stop.tip_in_tracker = Vector3(item, "point_mm");
    stop.shaft_in_tracker = Vector3(item, "shaft");
    if (stop.shaft_in_tracker.norm() < 1e-9) item.FailAt("shaft", "must not be zero");
    stop.dwell_s = item.Required<double>("dwell_s", InRange(0.0, 1e6));
    stop.rock_deg = item.Optional<double>("rock_deg", 0.0, InRange(0.0, 45.0));
    item.RejectUnknownKeys();
    stops.push_back(stop);
  }
  if (stops.empty()) node.FailAt("stops", "needs at least one stop");
  const Eigen::Vector3d tip = Vector3(node, "tip_mm");
  if (tip.norm() < 1e-9) node.FailAt("tip_mm", "the tip must not be at the tool origin");
  TourTiming timing;
  timing.move_s = node.Required<double>("move_s", Positive());
  timing.start_s = node.Optional<double>("start_s", 0.0, InRange(0.0, 1e6));
  timing.lift_mm = node.Optional<double>("lift_mm", 10.0, InRange(0.0, 500.0));
  timing.loop = node.Optional<bool>("loop", false);
  return MakeTouchTour(std::move(stops), tip, timing);
}

std::unique_ptr<Motion> ParseMotion(const ConfigNode& node);

// A scripted session: each phase's motion on its own clock, one after another (MakePhases).
std::unique_ptr<Motion> PhasesMotion(const ConfigNode& node) {
  std::vector<MotionPhase> phases;
  for (const ConfigNode& item : node.Required<std::vector<ConfigNode>>("phases")) {
    MotionPhase phase;
    phase.duration_s = item.Required<double>("duration_s", Positive());
    phase.motion = ParseMotion(item.Required<ConfigNode>("motion"));
    item.RejectUnknownKeys();
    phases.push_back(std::move(phase));
  }
  if (phases.empty()) node.FailAt("phases", "needs at least one phase");
  return MakePhases(std::move(phases));
}

std::unique_ptr<Motion> ParseMotion(const ConfigNode& node) {
  const std::string type =
      node.Required<std::string>("type", OneOf({"static", "pivot", "spin", "sweep", "touch_points",
                                                "head_like", "recorded", "touch_tour", "phases"}));
  std::unique_ptr<Motion> motion;
  if (type == "static") {
    motion = MakeStatic(Pose(node, "pose"));
  } else if (type == "pivot") {
    motion = MakePivot(Pose(node, "pose"), Vector3(node, "tip_mm"),
                       node.Required<double>("cone_half_angle_deg", InRange(0.0, 80.0)),
                       node.Required<double>("period_s", Positive()),
                       node.Optional<double>("spin_deg", 0.0));
  } else if (type == "spin") {
    motion =
        MakeSpin(Pose(node, "pose"), Vector3(node, "tip_mm"), Vector3(node, "shaft"),
                 node.Required<double>("spin_deg"), node.Required<double>("period_s", Positive()));
  } else if (type == "sweep") {
    motion = MakeSweep(Pose(node, "from"), Pose(node, "to"),
                       node.Required<double>("period_s", Positive()));
  } else if (type == "touch_points") {
    std::vector<Eigen::Vector3d> points;
    for (const ConfigNode& point : node.Required<std::vector<ConfigNode>>("points_mm")) {
      const std::vector<double> xyz = point.As<std::vector<double>>();
      if (xyz.size() != 3) point.Fail("expected 3 numbers [x, y, z]");
      points.emplace_back(xyz[0], xyz[1], xyz[2]);
    }
    if (points.empty()) node.FailAt("points_mm", "needs at least one point");
    motion = MakeTouchPoints(points, Vector3(node, "tip_mm"), Pose(node, "pose").linear(),
                             node.Required<double>("move_s", Positive()),
                             node.Required<double>("dwell_s", InRange(0.0, 1e6)));
  } else if (type == "head_like") {
    motion = MakeHeadLike(Pose(node, "pose"), node.Required<double>("amplitude_mm"),
                          node.Required<double>("amplitude_deg"),
                          static_cast<unsigned>(node.Optional<int>("seed", 1, AtLeast(0))));
  } else if (type == "touch_tour") {
    motion = TouchTourMotion(node);
  } else if (type == "phases") {
    motion = PhasesMotion(node);
  } else {
    motion = RecordedMotion(node);
  }
  node.RejectUnknownKeys();
  return motion;
}

// A .rom or geometry path: beside the scenario file, else among the shared NDI definitions.
std::filesystem::path FindDefinition(const ConfigNode& node, std::string_view key) {
  const std::string written = node.Required<std::string>(key, NotEmpty());
  const std::filesystem::path beside = node.ResolvePath(written);
  if (std::filesystem::exists(beside)) return beside;
  const std::filesystem::path shared = NdiToolDefinitionsDir() / written;
  if (std::filesystem::exists(shared)) return shared;
  node.FailAt(key, "no such file beside the scenario (" + beside.string() +
                       ") or in the NDI tool definitions (" + shared.string() + ")");
}

// An optional list of [start_s, end_s) intervals (empty when the key is absent).
std::vector<TimeInterval> Intervals(const ConfigNode& node, const char* key) {
  std::vector<TimeInterval> intervals;
  if (!node.Has(key)) return intervals;
  for (const ConfigNode& interval : node.Required<std::vector<ConfigNode>>(key)) {
    const std::vector<double> se = interval.As<std::vector<double>>();
    if (se.size() != 2 || !(se[0] < se[1])) interval.Fail("expected [start_s, end_s], start < end");
    intervals.push_back({se[0], se[1]});
  }
  return intervals;
}

bool IsCameraOnly(const ConfigNode& tool) {
  return !tool.Has("rom") && !tool.Has("geometry");
}

SimulatedTool ParseTool(const ConfigNode& node) {
  SimulatedTool tool;
  tool.name = node.Required<std::string>("name", NotEmpty());
  if (IsCameraOnly(node)) {  // seen by the cameras only: no markers, no NDI line of sight
    for (const char* key : {"dropouts", "disabled"}) {
      if (node.Has(key)) {
        node.FailAt(key,
                    "applies to NDI tools only; this tool has no \"rom\" or \"geometry\" "
                    "(camera-only: hide it from a camera with the camera's occluders)");
      }
    }
    tool.motion = ParseMotion(node.Required<ConfigNode>("motion"));
    node.RejectUnknownKeys();
    return tool;
  }
  const bool has_rom = node.Has("rom");
  const bool has_geometry = node.Has("geometry");
  if (has_rom == has_geometry) node.Fail("needs exactly one of \"rom\" and \"geometry\"");
  const char* key = has_rom ? "rom" : "geometry";
  const std::filesystem::path path = FindDefinition(node, key);
  try {
    tool.geometry = has_rom ? ndi::LoadRomFile(path).geometry : ndi::LoadToolGeometryJson(path);
  } catch (const std::exception& e) {
    node.FailAt(key, e.what());
  }
  tool.motion = ParseMotion(node.Required<ConfigNode>("motion"));
  tool.dropouts = Intervals(node, "dropouts");
  tool.disabled = Intervals(node, "disabled");
  node.RejectUnknownKeys();
  return tool;
}

std::optional<TimeInterval> Interval(const ConfigNode& faults, std::string_view key) {
  if (!faults.Has(key)) return std::nullopt;
  const ConfigNode node = faults.Required<ConfigNode>(key);
  const double at = node.Required<double>("at_s", InRange(0.0, 1e9));
  const double seconds = node.Required<double>("seconds", Positive());
  node.RejectUnknownKeys();
  return TimeInterval{at, at + seconds};
}

ScenarioCamera ParseCamera(const ConfigNode& node) {
  ScenarioCamera camera;
  camera.name = node.Required<std::string>("name", NotEmpty());
  if (camera.name.size() > 20) {
    node.FailAt("name", "at most 20 characters (the OpenIGTLink DEVICE_NAME of its images)");
  }
  camera.camera_to_room = Pose(node, "pose");
  SimCamera& k = camera.intrinsics;
  k.width = node.Required<int>("width", InRange(8, 65535));
  k.height = node.Required<int>("height", InRange(8, 65535));
  k.fx = node.Required<double>("fx", Positive());
  k.fy = node.Required<double>("fy", Positive());
  k.cx = node.Required<double>("cx");
  k.cy = node.Required<double>("cy");
  if (node.Has("distortion")) {
    k.distortion = node.Required<std::vector<double>>("distortion");
    const std::size_t n = k.distortion.size();
    if (n != 4 && n != 5 && n != 8) {
      node.FailAt("distortion", "expected 4, 5 or 8 OpenCV coefficients (k1, k2, p1, p2[, k3...])");
    }
  }
  camera.rate_hz = node.Required<double>("rate_hz", InRange(0.1, 120.0));
  camera.igtl_port = node.Required<int>("igtl_port", InRange(0, 65535));
  camera.blur_px = node.Optional<double>("blur_px", camera.blur_px, InRange(0.0, 10.0));
  camera.noise_grey = node.Optional<double>("noise_grey", camera.noise_grey, InRange(0.0, 100.0));
  camera.exposure = node.Optional<double>("exposure", camera.exposure, InRange(0.01, 10.0));
  if (node.Has("occluders")) {
    for (const ConfigNode& item : node.Required<std::vector<ConfigNode>>("occluders")) {
      ScenarioOccluder occluder;
      const std::vector<double> rect = item.Required<std::vector<double>>("rect_px");
      if (rect.size() != 4 || !(rect[0] < rect[2]) || !(rect[1] < rect[3])) {
        item.FailAt("rect_px", "expected [x0, y0, x1, y1] with x0 < x1 and y0 < y1");
      }
      occluder.rect.x0 = rect[0];
      occluder.rect.y0 = rect[1];
      occluder.rect.x1 = rect[2];
      occluder.rect.y1 = rect[3];
      occluder.rect.reflectance =
          item.Optional<double>("reflectance", occluder.rect.reflectance, InRange(0.0, 1.0));
      occluder.during = Intervals(item, "during");
      item.RejectUnknownKeys();
      camera.occluders.push_back(occluder);
    }
  }
  node.RejectUnknownKeys();
  return camera;
}

ScenarioTagBody ParseTagBody(const ConfigNode& node, const std::set<std::string>& tool_names) {
  ScenarioTagBody body;
  body.tool = node.Required<std::string>("tool", NotEmpty());
  if (!tool_names.count(body.tool)) node.FailAt("tool", "no tool named " + body.tool);
  const std::filesystem::path file = node.ResolvePath(node.Required<std::string>("layout"));
  try {
    body.layout = LoadTagLayout(file);
  } catch (const std::exception& e) {
    node.FailAt("layout", e.what());
  }
  if (node.Has("tags_to_tool")) body.tags_to_tool = Pose(node, "tags_to_tool");
  node.RejectUnknownKeys();
  return body;
}

ScenarioBoard ParseBoard(const ConfigNode& node, const std::set<std::string>& tool_names) {
  ScenarioBoard board;
  board.tool = node.Required<std::string>("tool", NotEmpty());
  if (!tool_names.count(board.tool)) node.FailAt("tool", "no tool named " + board.tool);
  try {
    board.board = calibration::ParseBoardSpec(node.Required<std::string>("board", NotEmpty()));
  } catch (const std::invalid_argument& e) {
    node.FailAt("board", e.what());
  }
  if (node.Has("board_to_tool")) board.board_to_tool = Pose(node, "board_to_tool");
  node.RejectUnknownKeys();
  return board;
}

void ParseCameras(const ConfigNode& root, Scenario& scenario) {
  std::set<std::string> names;
  for (const SimulatedTool& tool : scenario.tools) names.insert(tool.name);
  for (const SimulatedTool& tool : scenario.camera_only_tools) names.insert(tool.name);
  if (root.Has("cameras")) {
    std::set<std::string> camera_names;
    std::set<int> ports;
    for (const ConfigNode& node : root.Required<std::vector<ConfigNode>>("cameras")) {
      ScenarioCamera camera = ParseCamera(node);
      if (!camera_names.insert(camera.name).second)
        node.FailAt("name", "a second camera named " + camera.name);
      if (names.count(camera.name))
        node.FailAt("name", camera.name + " is also a tool's name; a frame needs one meaning");
      if (camera.igtl_port != 0 && !ports.insert(camera.igtl_port).second)
        node.FailAt("igtl_port", "a second camera on port " + std::to_string(camera.igtl_port));
      scenario.cameras.push_back(std::move(camera));
    }
  }
  if (root.Has("tag_bodies")) {
    for (const ConfigNode& node : root.Required<std::vector<ConfigNode>>("tag_bodies")) {
      ScenarioTagBody body = ParseTagBody(node, names);
      if (!scenario.tag_bodies.empty() &&
          body.layout.family != scenario.tag_bodies.front().layout.family) {
        node.FailAt("layout", "tag family " + body.layout.family + " differs from " +
                                  scenario.tag_bodies.front().layout.family +
                                  " of the first tag body (one family per scenario)");
      }
      scenario.tag_bodies.push_back(std::move(body));
    }
  }
  if (root.Has("boards")) {
    for (const ConfigNode& node : root.Required<std::vector<ConfigNode>>("boards")) {
      scenario.boards.push_back(ParseBoard(node, names));
    }
    if (!scenario.tag_bodies.empty()) {
      root.FailAt("boards",
                  "a scenario has calibration \"boards\" or \"tag_bodies\", not both (its "
                  "cameras show either the board or the tags)");
    }
  }
}

Scenario FromRoot(const ConfigNode& root) {
  Scenario scenario;
  const ConfigNode tracker = root.Required<ConfigNode>("tracker");
  const std::string model =
      tracker.Required<std::string>("model", OneOf({"vicra", "spectra", "vega"}));
  scenario.tracker = TrackerModelByName(model);
  if (tracker.Has("frame_rate_hz")) {
    const double rate = tracker.Required<double>("frame_rate_hz", InRange(1.0, 400.0));
    scenario.tracker = model == "vega" ? VegaModel(rate) : scenario.tracker;
    scenario.tracker.frame_rate_hz = rate;
  }
  scenario.tracker.marker_noise_rms_mm = tracker.Optional<double>(
      "noise_rms_mm", scenario.tracker.marker_noise_rms_mm, InRange(0.0, 10.0));
  if (tracker.Has("pose")) scenario.tracker_to_room = Pose(tracker, "pose");
  tracker.RejectUnknownKeys();

  scenario.seed = static_cast<std::uint64_t>(root.Optional<int>("seed", 1, AtLeast(0)));
  std::set<std::string> names;
  for (const ConfigNode& node : root.Required<std::vector<ConfigNode>>("tools")) {
    SimulatedTool tool = ParseTool(node);
    if (!names.insert(tool.name).second) node.FailAt("name", "a second tool named " + tool.name);
    (IsCameraOnly(node) ? scenario.camera_only_tools : scenario.tools).push_back(std::move(tool));
  }
  if (scenario.tools.empty() && !root.Required<std::vector<ConfigNode>>("tools").empty() &&
      !root.Has("cameras")) {
    root.FailAt("tools", "every tool is camera-only, but the scenario has no \"cameras\"");
  }
  ParseCameras(root, scenario);
  if (root.Has("faults")) {
    const ConfigNode faults = root.Required<ConfigNode>("faults");
    scenario.faults.bad_crc_fraction =
        faults.Optional<double>("bad_crc_fraction", 0.0, InRange(0.0, 1.0));
    scenario.faults.truncated_fraction =
        faults.Optional<double>("truncated_fraction", 0.0, InRange(0.0, 1.0));
    scenario.faults.stall = Interval(faults, "stall");
    scenario.faults.close = Interval(faults, "close");
    faults.RejectUnknownKeys();
  }
  root.RejectUnknownKeys();
  return scenario;
}

}  // namespace

Scenario LoadScenario(const std::filesystem::path& file) {
  return FromRoot(LoadConfigFile(file));
}

Scenario ParseScenario(std::string_view text, const std::filesystem::path& file) {
  return FromRoot(ParseConfigText(text, file));
}

Scenario DefaultScenario() {
  Scenario scenario;
  scenario.tracker = VicraModel();
  const std::filesystem::path dir = NdiToolDefinitionsDir();
  // The reference frame faces the tracker (its markers lie in its y-z plane, normals along x),
  // 0.9 m away; the stylus 12 cm beside it, moving a few millimetres and degrees.
  const Rigid3 reference_to_tracker = FromRotationVector(Eigen::Vector3d(0, -1.5707963267948966, 0),
                                                         Eigen::Vector3d(-40, -60, -900));
  const Rigid3 stylus_to_tracker =
      FromRotationVector(Eigen::Vector3d(0.2, -1.4, 0.1), Eigen::Vector3d(10, 80, -950));
  SimulatedTool reference;
  reference.name = "Reference";
  reference.geometry = ndi::LoadRomFile(dir / "8700339.rom").geometry;
  reference.motion = MakeStatic(reference_to_tracker);
  SimulatedTool stylus;
  stylus.name = "Stylus";
  stylus.geometry = ndi::LoadRomFile(dir / "8700340.rom").geometry;
  stylus.motion = MakeHeadLike(stylus_to_tracker, 3.0, 2.0, 7);
  scenario.tools.push_back(std::move(reference));
  scenario.tools.push_back(std::move(stylus));
  return scenario;
}

}  // namespace ostnav::sim
