// A tool defined only by our JSON marker geometry, brought up by the NDI driver: LoadTools builds
// its .rom (ndi/rom_writer.h), the driver uploads it with PVWR to the simulated Vega over a real
// loopback TCP socket, and the tool tracks OK within the noise of the ground truth. The scenario
// places the same JSON tool, so the simulator matches the upload by its markers (it has no part
// number) and reports the identity the built .rom holds.
#include "server/devices/ndi/ndi_tracker.h"

#include "tests/server/ndi_test_support.h"

#include "core/atomic_file.h"
#include "core/logging.h"
#include "ndi/tool_geometry_json.h"
#include "sim/ndi_server.h"
#include "sim/scenario.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

namespace ostnav::server {
namespace {

// Our own five-marker pointer (not an NDI part): markers in the tool's y-z plane, normals +x.
constexpr const char* kPointerJson = R"({
  "name": "Pointer",
  "markers_mm": [[0, 0, 0], [0, 0, 60], [0, 30, 95], [0, -20, 130], [0, 15, 160]],
  "normals": [[1, 0, 0], [1, 0, 0], [1, 0, 0], [1, 0, 0], [1, 0, 0]],
  "minimum_markers": 4
})";

std::filesystem::path WritePointerJson() {
  const std::filesystem::path path =
      std::filesystem::path(OSTNAV_BINARY_DIR) / "ndi_json_tool_test_pointer.json";
  WriteFileAtomically(path, kPointerJson, /*keep_previous=*/false);
  return path;
}

// Static tools facing the Vega (rotating by -90 degrees about y turns the normals' +x to the
// tracker's +z), 1.2-1.3 m deep, inside its pyramid volume.
sim::Scenario PointerScenario(const std::filesystem::path& pointer_json) {
  std::string json = R"({"tracker": {"model": "vega"}, "seed": 23, "tools": [
      {"name": "Reference", "rom": "8700339.rom",
       "motion": {"type": "static", "pose": {"translation_mm": [-40, -30, -1300],
                                            "rotation_vector_deg": [0, -90, 0]}}},
      {"name": "Pointer", "geometry": ")";
  json += pointer_json.string();
  json += R"(",
       "motion": {"type": "static", "pose": {"translation_mm": [60, 40, -1200],
                                            "rotation_vector_deg": [0, -90, 0]}}}]})";
  return sim::ParseScenario(json, std::filesystem::path(OSTNAV_SOURCE_DIR) / "test.json");
}

// Collects every frame the driver delivers; the test waits on it with a bound.
TEST(NdiJsonTool, LoadToolsBuildsARomWithTheJsonMarkers) {
  const std::filesystem::path path = WritePointerJson();
  ToolConfig tool;
  tool.name = "Pointer";
  tool.geometry = path;
  const std::vector<NdiToolDefinition> tools = NdiTracker::LoadTools({tool});
  ASSERT_EQ(tools.size(), 1u);
  EXPECT_EQ(tools[0].name, "Pointer");
  const ndi::ToolGeometry json = ndi::LoadToolGeometryJson(path);
  const ndi::ToolGeometry& rom = tools[0].rom.geometry;
  ASSERT_EQ(rom.markers_mm.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_LT((rom.markers_mm[i] - json.markers_mm[i]).norm(), 1e-5) << i;  // float32 storage
  }
  EXPECT_EQ(rom.minimum_markers, 4);
  EXPECT_EQ(tools[0].rom.bytes.size(), ndi::kRomSize);
  EXPECT_EQ(ndi::PvwrCommands(0x0A, tools[0].rom.bytes).size(), 12u);  // 752 bytes, 64 a time
}

TEST(NdiJsonTool, AnUnusableJsonGeometryIsRefusedNamingTheTool) {
  const std::filesystem::path path =
      std::filesystem::path(OSTNAV_BINARY_DIR) / "ndi_json_tool_test_two_markers.json";
  WriteFileAtomically(path, R"({"name": "Pair", "markers_mm": [[0, 0, 0], [0, 0, 50]]})",
                      /*keep_previous=*/false);
  ToolConfig tool;
  tool.name = "Pair";
  tool.geometry = path;
  try {
    NdiTracker::LoadTools({tool});
    FAIL() << "a two-marker tool was loaded";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("tool 'Pair'"), std::string::npos) << what;
    EXPECT_NE(what.find("2 markers"), std::string::npos) << what;
  }
}

TEST(NdiJsonTool, AJsonToolTracksOnTheSimulatedVegaOverTcp) {
  const std::filesystem::path pointer_json = WritePointerJson();
  const sim::Scenario scenario = PointerScenario(pointer_json);
  sim::NdiServerOptions options;
  options.transport = sim::NdiTransport::kTcp;
  options.port = 0;
  sim::NdiServer server(scenario, options);

  ToolConfig reference;
  reference.name = "Reference";
  reference.rom = sim::NdiToolDefinitionsDir() / "8700339.rom";
  ToolConfig pointer;
  pointer.name = "Pointer";
  pointer.geometry = pointer_json;
  NdiDeviceConfig config;
  config.model = NdiModel::kVega;
  config.transport = NdiTransport::kTcp;
  config.tcp = NdiTcpConfig{"127.0.0.1", server.port()};

  FrameLog log;
  NdiTracker tracker(config, NdiTracker::LoadTools({reference, pointer}), log.Callback(),
                     FastTiming());
  tracker.Start();
  ASSERT_TRUE(log.WaitFor(CountFrames(20), 5.0));
  tracker.Stop();
  const auto frames = log.frames();

  // Every frame before Stop (whose last frame is all MISSING) has the pointer OK, within the
  // noise of the truth: the Vega's marker noise on a 5-marker tool gives well under 1 mm at the
  // tool origin and under a degree.
  const std::size_t pointer_index = 1;
  const Rigid3 truth = scenario.ToolToTracker(pointer_index, 0.0);  // static scenario
  double sum_squared_mm = 0, worst_mm = 0, worst_deg = 0;
  for (std::size_t k = 0; k + 1 < frames.size(); ++k) {
    const NdiToolMeasurement& m = Tool(frames[k], "Pointer");
    ASSERT_EQ(m.tool_to_tracker.status, PoseStatus::kOk) << "frame " << m.frame_number;
    EXPECT_EQ(Tool(frames[k], "Reference").tool_to_tracker.status, PoseStatus::kOk);
    const double error_mm =
        (m.tool_to_tracker.transform.translation() - truth.translation()).norm();
    const double error_deg = DegreesFromRadians(
        RotationAngleBetween(m.tool_to_tracker.transform.rotation(), truth.rotation()));
    sum_squared_mm += error_mm * error_mm;
    worst_mm = std::max(worst_mm, error_mm);
    worst_deg = std::max(worst_deg, error_deg);
    EXPECT_GT(m.rms_error_mm, 0.0);
    EXPECT_LT(m.rms_error_mm, 1.0);
  }
  EXPECT_LT(worst_mm, 1.0);
  EXPECT_LT(worst_deg, 1.0);
  EXPECT_EQ(Tool(frames.back(), "Pointer").tool_to_tracker.status, PoseStatus::kMissing);
  OSTNAV_LOG_INFO("measured: JSON pointer over "
                  << frames.size() - 1 << " frames, translation error RMS "
                  << std::sqrt(sum_squared_mm / (frames.size() - 1)) << " mm, worst " << worst_mm
                  << " mm, worst " << worst_deg << " deg");
}

}  // namespace
}  // namespace ostnav::server
