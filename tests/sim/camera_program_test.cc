// ostnav-sim with a scenario that has a camera, run as the server runs it (`ostnav-sim ndi ...`):
// the camera's OpenIGTLink IMAGE stream is served beside the NDI tracker, and both ground truths
// share one scenario clock, so the camera and the tracker see the same motion at the same
// instants (CamAToTracker * ReferenceToCamA(t) = ReferenceToTracker(t)).
#include "core/clock.h"
#include "core/sequence_file.h"
#include "core/tcp.h"
#include "igtl/connection.h"
#include "igtl/image_message.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

namespace ostnav {
namespace {

namespace fs = std::filesystem;

const std::string kSim = std::string(OSTNAV_BINARY_DIR) + "/bin/ostnav-sim";

int FreePort() {
  TcpListener listener(0);
  return listener.port();  // closed again here; the simulator binds it a moment later
}

TEST(CameraProgram, StreamsTheCameraAndWritesBothTruthsOnOneClock) {
  const fs::path dir =
      fs::temp_directory_path() / ("ostnav_camera_program_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "reference-tags.json")
      << R"({"body": "Reference", "tags": [{"id": 4, "size_mm": 40, "translation_mm": [0, 0, 0],
                                              "rotation_deg": [0, 0, 0]}]})";
  const int port = FreePort();
  // The Reference sweeps 40 mm in front of the tracker; the camera beside the tracker looks at
  // it (rotated 180 degrees about x: its z axis along the room's -z).
  std::ofstream(dir / "scenario.json") << R"({
    "tracker": {"model": "vicra"},
    "tools": [{"name": "Reference", "rom": "8700339.rom",
               "motion": {"type": "sweep",
                          "from": {"translation_mm": [-20, 0, -600], "rotation_vector_deg": [180, 0, 0]},
                          "to": {"translation_mm": [20, 0, -600], "rotation_vector_deg": [180, 0, 0]},
                          "period_s": 2}}],
    "cameras": [{"name": "CamA",
                 "pose": {"translation_mm": [100, 0, -100], "rotation_vector_deg": [180, 0, 0]},
                 "width": 640, "height": 480, "fx": 600, "fy": 600, "cx": 319.5, "cy": 239.5,
                 "rate_hz": 10, "igtl_port": )" +
                                              std::to_string(port) + R"(}],
    "tag_bodies": [{"tool": "Reference", "layout": "reference-tags.json"}]
  })";
  const fs::path truth = dir / "truth.igs.mha";
  const std::string command = kSim + " ndi --tcp 127.0.0.1:0 --scenario " +
                              (dir / "scenario.json").string() + " --truth " + truth.string() +
                              " --seconds 3 2> " + (dir / "stderr.txt").string();
  FILE* sim = ::popen(command.c_str(), "r");
  ASSERT_NE(sim, nullptr);
  char line[256] = {};
  ASSERT_NE(std::fgets(line, sizeof line, sim), nullptr) << "no address line";
  EXPECT_NE(std::string(line).find("127.0.0.1:"), std::string::npos) << line;

  std::vector<igtl::Message> images;
  {
    igtl::Connection camera = igtl::Connection::Connect("127.0.0.1", port, 2.0);
    const double end = NowSeconds() + 10.0;
    while (images.size() < 3 && NowSeconds() < end) {
      if (auto message = camera.Receive(0.2)) images.push_back(std::move(*message));
    }
  }
  const int status = ::pclose(sim);  // it stops by itself after 3 s
  EXPECT_EQ(status, 0);
  ASSERT_GE(images.size(), 3u);
  EXPECT_EQ(images[0].type, "IMAGE");
  EXPECT_EQ(images[0].device_name, "CamA");
  EXPECT_EQ(igtl::ReadImageMessage(images[0]).width, 640);

  // The camera truth beside the NDI truth: X.igs.mha -> X-CamA.igs.mha.
  const Sequence ndi = ReadSequenceFile(truth);
  const Sequence camera = ReadSequenceFile(dir / "truth-CamA.igs.mha");
  ASSERT_GT(camera.frames.size(), 10u);
  // At every instant both saw (Vicra 20 Hz, camera 10 Hz: every camera frame), the camera's view
  // of the Reference carried into the tracker frame is the tracker's truth.
  std::map<long, std::size_t> ndi_at_ms;
  for (std::size_t i = 0; i < ndi.frames.size(); ++i) {
    ndi_at_ms[std::lround(ndi.frames[i].timestamp_s * 1000)] = i;
  }
  int compared = 0;
  for (const SequenceFrame& frame : camera.frames) {
    const auto at = ndi_at_ms.find(std::lround(frame.timestamp_s * 1000));
    if (at == ndi_at_ms.end()) continue;
    const Rigid3 camera_to_tracker = FromMatrix(frame.FindTransform("CamAToTracker")->matrix);
    const Rigid3 reference_to_camera =
        FromMatrix(frame.FindTransform("ReferenceToCamA")->matrix, 1e-5);
    const Rigid3 reference_to_tracker =
        FromMatrix(ndi.frames[at->second].FindTransform("ReferenceToTracker")->matrix, 1e-5);
    EXPECT_LT(((camera_to_tracker * reference_to_camera).translation() -
               reference_to_tracker.translation())
                  .norm(),
              1e-3)
        << "t " << frame.timestamp_s;
    ++compared;
  }
  EXPECT_GT(compared, 10);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ostnav
