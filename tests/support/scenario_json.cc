#include "tests/support/scenario_json.h"

#include "core/tcp.h"
#include "tests/support/live_processes.h"

#include <Eigen/Geometry>

#include <sstream>

namespace ostnav::test {

std::string Json3(const Eigen::Vector3d& v) {
  std::ostringstream text;
  text.precision(17);
  text << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return text.str();
}

std::string JsonPose(const Rigid3& pose) {
  const Eigen::AngleAxisd angle_axis(pose.linear());
  std::string text = "{\"translation_mm\": ";
  text += Json3(pose.translation());
  text += ", \"rotation_vector_deg\": ";
  text += Json3(angle_axis.axis() * DegreesFromRadians(angle_axis.angle()));
  text += "}";
  return text;
}

void WriteStylusRoom(const std::filesystem::path& dir, const std::string& rom_dir,
                     const Rigid3& reference_to_tracker, const std::string& stylus_motion, int seed,
                     const std::string& secret) {
  WriteFile(dir / "scenario.json", R"({
  "tracker": {"model": "vega", "frame_rate_hz": 60},
  "seed": )" + std::to_string(seed) + R"(,
  "tools": [
    {"name": "Reference", "rom": ")" + rom_dir +
                                       R"(8700339.rom",
     "motion": {"type": "static", "pose": )" +
                                       JsonPose(reference_to_tracker) + R"(}},
    {"name": "Stylus", "rom": ")" + rom_dir +
                                       R"(8700340.rom", "motion": )" + stylus_motion + R"(}
  ]
})");
  int sim_port = 0;
  {
    TcpListener probe(0);  // a free port for the simulator
    sim_port = probe.port();
  }
  WriteFile(dir / "config.json", R"({
  "server": {"bind_address": "127.0.0.1", "port": 18944, "control_secret": ")" +
                                     secret + R"("},
  "devices": [{"name": "Tracker", "type": "ndi", "model": "vega", "transport": "tcp",
               "tcp": {"host": "127.0.0.1", "port": )" +
                                     std::to_string(sim_port) + R"(},
               "simulate": "scenario.json"}],
  "tools": [{"name": "Reference", "device": "Tracker", "rom": ")" +
                                     rom_dir + R"(8700339.rom"},
            {"name": "Stylus", "device": "Tracker", "rom": ")" +
                                     rom_dir + R"(8700340.rom"}],
  "calibrations": ["calibrations/StylusTipToStylus.json"],
  "publish": ["StylusToTracker", "ReferenceToTracker", "StylusTipToReference"],
  "log": {"level": "warning"}
})");
}

}  // namespace ostnav::test
