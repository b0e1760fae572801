#include "sim/camera_scene.h"

#include <charconv>
#include <cmath>
#include <map>

namespace ostnav::sim {

double CameraFrameTime(const ScenarioCamera& camera, std::int64_t k) {
  return static_cast<double>(k) / camera.rate_hz;
}

std::int64_t CameraFrameAtOrAfter(const ScenarioCamera& camera, double t) {
  if (t <= 0) return 0;
  // The small tolerance keeps frame k when t is k / rate up to rounding.
  return static_cast<std::int64_t>(std::ceil(t * camera.rate_hz - 1e-9));
}

std::vector<SimTagBody> TagBodiesInCamera(const Scenario& scenario, std::size_t camera, double t) {
  const Rigid3 room_to_camera = scenario.cameras.at(camera).camera_to_room.inverse();
  std::vector<SimTagBody> bodies;
  std::map<std::string, std::size_t> index_of_tool;
  for (const ScenarioTagBody& tag_body : scenario.tag_bodies) {
    auto [it, added] = index_of_tool.emplace(tag_body.tool, bodies.size());
    if (added) {
      SimTagBody body;
      body.name = tag_body.tool;
      body.body_to_camera = room_to_camera * scenario.ToolToRoom(tag_body.tool, t);
      bodies.push_back(std::move(body));
    }
    SimTagBody& body = bodies[it->second];
    for (const TagPlacement& placement : tag_body.layout.tags) {
      body.tags.push_back(
          {placement.id, placement.size_mm, tag_body.tags_to_tool * placement.tag_to_body});
    }
  }
  return bodies;
}

RenderOptions CameraRenderOptions(const Scenario& scenario, std::size_t camera, double t,
                                  std::int64_t frame, int supersampling) {
  const ScenarioCamera& c = scenario.cameras.at(camera);
  RenderOptions options;
  options.supersampling = supersampling;
  options.blur_sigma_px = c.blur_px;
  options.noise_sigma_grey = c.noise_grey;
  options.exposure = c.exposure;
  for (const ScenarioOccluder& occluder : c.occluders) {
    if (occluder.ActiveAt(t)) options.occluders.push_back(occluder.rect);
  }
  // Distinct per camera and frame, the same on every run of the scenario.
  options.seed = static_cast<unsigned>(scenario.seed * 1000003u + camera * 7919u +
                                       static_cast<std::uint64_t>(frame) * 104729u);
  return options;
}

std::string ScenarioTagFamily(const Scenario& scenario) {
  return scenario.tag_bodies.empty() ? "tag36h11" : scenario.tag_bodies.front().layout.family;
}

namespace {

std::string ShortestText(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

}  // namespace

Rigid3 BoardToCamera(const Scenario& scenario, std::size_t camera, std::size_t board, double t) {
  const ScenarioBoard& b = scenario.boards.at(board);
  return scenario.cameras.at(camera).camera_to_room.inverse() * scenario.ToolToRoom(b.tool, t) *
         b.board_to_tool;
}

void AddBoardTruth(const Scenario& scenario, std::size_t camera, double t,
                   std::size_t points_in_view, std::size_t points, SequenceFrame& truth) {
  if (scenario.boards.empty()) return;
  const ScenarioCamera& c = scenario.cameras.at(camera);
  const ScenarioBoard& board = scenario.boards.front();
  SequenceTransform transform;
  transform.name = board.tool;
  transform.name += "To";
  transform.name += c.name;
  transform.matrix = (c.camera_to_room.inverse() * scenario.ToolToRoom(board.tool, t)).matrix();
  transform.status =
      points > 0 && points_in_view == points ? PoseStatus::kOk : PoseStatus::kMissing;
  truth.transforms.insert(truth.transforms.begin(), std::move(transform));
}

SequenceFrame CameraTruthFrame(const Scenario& scenario, std::size_t camera, std::int64_t frame,
                               double t, double exposure_unix_s, const RenderedFrame& rendered) {
  const ScenarioCamera& c = scenario.cameras.at(camera);
  SequenceFrame truth;
  truth.timestamp_s = t;
  truth.unfiltered_timestamp_s = t;
  truth.frame_number = frame;
  const Rigid3 room_to_camera = c.camera_to_room.inverse();
  std::map<std::string, bool> seen;  // per tool, in the order of first appearance below
  std::vector<std::string> tools;
  for (const ScenarioTagBody& tag_body : scenario.tag_bodies) {
    if (seen.emplace(tag_body.tool, false).second) tools.push_back(tag_body.tool);
  }
  for (const TagTruth& tag : rendered.tags) {
    if (tag.in_view && tag.occluded_fraction < kOccludedLimit) seen[tag.body] = true;
  }
  for (const std::string& tool : tools) {
    SequenceTransform transform;
    transform.name = tool;
    transform.name += "To";
    transform.name += c.name;
    transform.matrix = (room_to_camera * scenario.ToolToRoom(tool, t)).matrix();
    transform.status = seen[tool] ? PoseStatus::kOk : PoseStatus::kMissing;
    truth.transforms.push_back(std::move(transform));
  }
  SequenceTransform camera_to_tracker;
  camera_to_tracker.name = c.name;
  camera_to_tracker.name += "ToTracker";
  camera_to_tracker.matrix = scenario.CameraToTracker(camera).matrix();
  camera_to_tracker.status = PoseStatus::kOk;
  truth.transforms.push_back(std::move(camera_to_tracker));
  truth.fields.push_back({"ExposureUnixTime", ShortestText(exposure_unix_s)});
  return truth;
}

}  // namespace ostnav::sim
