#pragma once
// What a scenario camera sees at one instant, and its ground truth: the scenario's tag bodies
// placed in the camera frame (the camera is OpenCV's: x right, y down, z forward), the render
// options of that camera at that time, and the truth frame written for every rendered image.
//
//   const double t = CameraFrameTime(camera, k);
//   RenderedFrame frame = renderer.Render(TagBodiesInCamera(scenario, c, t),
//                                         CameraRenderOptions(scenario, c, t, k, supersampling));
//   writer.Append(CameraTruthFrame(scenario, c, k, t, exposure_unix_s, frame));
//
// Truth frame of camera CamA's frame k: Timestamp = scenario time t (the NDI truth's clock),
// FrameNumber = k, the field ExposureUnixTime = the IMAGE header's time in Unix seconds, and
//   <Tool>ToCamA   for every tool carrying tags: OK when at least one of its tags is in view,
//                  facing the camera and less than kOccludedLimit covered; MISSING otherwise
//                  (the matrix is the true pose in every case);
//   CamAToTracker  the camera's static pose, OK.

#include "core/sequence_file.h"
#include "sim/camera/tag_renderer.h"
#include "sim/scenario.h"

#include <cstdint>
#include <string>
#include <vector>

namespace ostnav::sim {

// A tag more covered than this does not count as seen in the truth.
inline constexpr double kOccludedLimit = 0.05;

// Scenario time (s) of frame k of a camera: k / rate_hz.
double CameraFrameTime(const ScenarioCamera& camera, std::int64_t k);
// The first frame at or after scenario time t.
std::int64_t CameraFrameAtOrAfter(const ScenarioCamera& camera, double t);

// One SimTagBody per tool that carries tags (several layouts on one tool are merged), named by
// the tool, its frame the tool frame, placed at ToolToCamera(t) = inverse(CameraToRoom) *
// ToolToRoom(t).
std::vector<SimTagBody> TagBodiesInCamera(const Scenario& scenario, std::size_t camera, double t);

// The camera's blur, noise and exposure, the occluders active at t, and a noise seed that
// differs per camera and frame (and replays with the scenario's seed).
RenderOptions CameraRenderOptions(const Scenario& scenario, std::size_t camera, double t,
                                  std::int64_t frame, int supersampling);

// The tag family of the scenario's tag bodies (tag36h11 when there are none).
std::string ScenarioTagFamily(const Scenario& scenario);

// Where board `board` of the scenario is in camera `camera` at scenario time t:
// inverse(CameraToRoom) * ToolToRoom(t) * BoardToTool.
Rigid3 BoardToCamera(const Scenario& scenario, std::size_t camera, std::size_t board, double t);

// A scenario with boards: its truth frame (as CameraTruthFrame's, without tags) also holds
// <Tool>To<Camera> of the board's tool, OK when every board point is inside the image
// (`points_in_view` of `points` in all), MISSING otherwise.
void AddBoardTruth(const Scenario& scenario, std::size_t camera, double t,
                   std::size_t points_in_view, std::size_t points, SequenceFrame& truth);

SequenceFrame CameraTruthFrame(const Scenario& scenario, std::size_t camera, std::int64_t frame,
                               double t, double exposure_unix_s, const RenderedFrame& rendered);

}  // namespace ostnav::sim
