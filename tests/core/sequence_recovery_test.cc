// Recovering a tracking recording whose writer died inside a flush: SequenceWriter writes the new
// frame lines from where the old `ElementDataFile` line stood, then that line, then the header's
// frame count, so a crash can leave any prefix of those writes. Every frame flushed before, and
// every new frame whose lines are complete, comes back; nothing else.

#include "core/sequence_recovery.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace ostnav {
namespace {

std::string ReadBytes(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
}

SequenceFrame TrackingFrame(int i) {
  SequenceFrame frame;
  frame.timestamp_s = 0.02 * i + 0.125;
  frame.frame_number = i;
  SequenceTransform stylus;
  stylus.name = "StylusToTracker";
  stylus.matrix(0, 3) = 0.5 * i;
  stylus.matrix(2, 3) = -1500.0 + i / 8.0;
  stylus.status = i % 7 == 0 ? PoseStatus::kMissing : PoseStatus::kOk;
  frame.transforms.push_back(stylus);
  SequenceTransform reference = stylus;
  reference.name = "ReferenceToTracker";
  reference.matrix(1, 3) = 10.0 + i;
  reference.status = PoseStatus::kOk;
  frame.transforms.push_back(reference);
  return frame;
}

class SequenceRecovery : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("ostnav_seq_recovery_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    const std::filesystem::path path = dir_ / "session.igs.mha";
    SequenceWriter writer(path, Sequence{});
    for (int i = 0; i < 30; ++i) {
      writer.Append(TrackingFrame(i));
      if (i == 19) {
        writer.Flush();
        after_20_ = ReadBytes(path);
      }
    }
    writer.Flush();
    after_30_ = ReadBytes(path);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // The file as a crash inside the third flush leaves it: the header as after the second flush
  // (the count is rewritten last), then the first `written` bytes of what the flush writes from
  // the old ElementDataFile line on.
  std::string CrashedAfter(std::size_t written) const {
    const std::size_t tail = after_20_.find("\nElementDataFile = LOCAL\n") + 1;
    return after_20_.substr(0, tail) + after_30_.substr(tail, written);
  }
  std::size_t FlushBytes() const {
    return after_30_.size() - (after_20_.find("\nElementDataFile = LOCAL\n") + 1);
  }

  std::filesystem::path dir_;
  std::string after_20_, after_30_;
};

TEST_F(SequenceRecovery, EveryCompleteFrameComesBackWhereverTheFlushWasCut) {
  std::size_t previous = 20;
  for (std::size_t written = 0; written <= FlushBytes(); written += 5) {
    const std::string bytes = CrashedAfter(written);
    EXPECT_THROW(ParseSequence(bytes, "crashed.igs.mha"), SequenceFileError) << written;
    const RecoveredSequence recovered = RecoverSequence(bytes, "crashed.igs.mha");
    EXPECT_FALSE(recovered.intact);
    EXPECT_FALSE(recovered.problem.empty());
    EXPECT_LE(recovered.frames_dropped, 1u);
    const std::size_t frames = recovered.sequence.frames.size();
    // Never fewer than were flushed, never more than were written, and more as more is written.
    ASSERT_GE(frames, 20u) << "cut " << written << " bytes into the flush";
    ASSERT_LE(frames, 30u);
    EXPECT_GE(frames, previous);
    previous = frames;
    for (std::size_t i = 0; i < frames; ++i) {
      EXPECT_EQ(recovered.sequence.frames[i], TrackingFrame(static_cast<int>(i)))
          << "frame " << i << " after a cut " << written << " bytes into the flush";
    }
  }
  // New lines written over part of the old ElementDataFile line leave a torn line behind them:
  // the frames before it still come back.
  const std::size_t old_tail = after_20_.find("\nElementDataFile = LOCAL\n") + 1;
  std::string overwritten = after_20_;
  overwritten.replace(old_tail, 9, after_30_.substr(old_tail, 9));  // "Seq_Frame" over "ElementDa"
  const RecoveredSequence from_torn = RecoverSequence(overwritten, "torn.igs.mha");
  EXPECT_EQ(from_torn.sequence.frames.size(), 20u);
  // The flush wrote everything but the count: all 30.
  EXPECT_EQ(RecoverSequence(CrashedAfter(FlushBytes()), "x").sequence.frames.size(), 30u);
}

TEST_F(SequenceRecovery, AnIntactFileIsReadAsItIs) {
  const std::filesystem::path path = dir_ / "session.igs.mha";
  const RecoveredSequence recovered = RecoverSequenceFile(path);
  EXPECT_TRUE(recovered.intact);
  EXPECT_TRUE(recovered.problem.empty());
  EXPECT_EQ(recovered.sequence, ReadSequenceFile(path));
  EXPECT_EQ(recovered.sequence.frames.size(), 30u);
}

TEST_F(SequenceRecovery, ADamagedHeaderOrAnImageBlockIsRefusedWithTheReason) {
  const std::size_t dim_size = after_30_.find("DimSize");
  try {
    RecoverSequence(after_30_.substr(0, dim_size), "header.igs.mha");
    ADD_FAILURE() << "a file cut before DimSize was recovered";
  } catch (const SequenceFileError& error) {
    EXPECT_NE(std::string(error.what()).find("header.igs.mha: cannot recover"), std::string::npos)
        << error.what();
  }
  // An image sequence cut short: its pixel block cannot be told whole from cut.
  Sequence images;
  images.pixels.width = 2;
  images.pixels.height = 2;
  const std::filesystem::path path = dir_ / "images.igs.mha";
  {
    SequenceWriter writer(path, images);
    for (int i = 0; i < 4; ++i) writer.Append(TrackingFrame(i), std::vector<std::uint8_t>(4, 7));
    writer.Flush();
  }
  const std::string bytes = ReadBytes(path);
  EXPECT_THROW(RecoverSequence(bytes.substr(0, bytes.size() - 3), "images.igs.mha"),
               SequenceFileError);
  EXPECT_THROW(RecoverSequenceFile(dir_ / "none.igs.mha"), SequenceFileError);
}

}  // namespace
}  // namespace ostnav
