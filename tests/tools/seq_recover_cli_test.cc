// ostnav-seq recover as a program: a recording cut inside a flush comes back with its complete
// frames into a new file; the damaged one is left as it was.

#include "core/sequence_file.h"
#include "tests/support/live_processes.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <string>

namespace ostnav {
namespace {

namespace fs = std::filesystem;

TEST(SeqRecoverCli, WritesTheCompleteFramesOfACutRecordingToANewFile) {
  const fs::path dir = fs::temp_directory_path() / ("ostnav_seq_cli_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path path = dir / "cut.igs.mha";
  {
    SequenceWriter writer(path, Sequence{});
    for (int i = 0; i < 12; ++i) {
      SequenceFrame frame;
      frame.timestamp_s = 0.05 * i;
      SequenceTransform tool;
      tool.name = "StylusToTracker";
      tool.matrix(0, 3) = i;
      tool.status = PoseStatus::kOk;
      frame.transforms.push_back(tool);
      writer.Append(frame);
    }
    writer.Flush();
  }
  // Cut in the middle of the last frame's lines, as a crash inside the flush would.
  std::string bytes = test::ReadFile(path);
  bytes.resize(bytes.find("Seq_Frame0011_StylusToTrackerTransformStatus"));
  test::WriteFile(path, bytes);

  const test::ProgramOutcome o =
      test::RunProgram("ostnav-seq recover " + path.string() + " " + (dir / "ok.igs.mha").string(),
                       dir / "recover", 30);
  EXPECT_EQ(o.exit_code, 0) << o.out << o.err;
  EXPECT_NE(o.out.find("recovered 11 frames; 1 cut short by the crash dropped"), std::string::npos)
      << o.out;
  const Sequence recovered = ReadSequenceFile(dir / "ok.igs.mha");
  ASSERT_EQ(recovered.frames.size(), 11u);
  EXPECT_DOUBLE_EQ(recovered.frames[10].transforms.at(0).matrix(0, 3), 10.0);
  EXPECT_EQ(test::ReadFile(path), bytes);  // the damaged file as it was

  const test::ProgramOutcome same = test::RunProgram(
      "ostnav-seq recover " + path.string() + " " + path.string(), dir / "same", 30);
  EXPECT_EQ(same.exit_code, 2) << same.err;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ostnav
