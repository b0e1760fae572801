// The recorder on a real FrameBus, writing real files: what is published comes back from the
// file (and through the replay device) frame by frame with the same transforms, statuses and
// times; the file is flushed while recording; a full queue drops and counts, never blocks.
#include "server/recording/recorder.h"

#include "core/clock.h"
#include "core/rigid_transform.h"
#include "core/sequence_file.h"
#include "server/devices/replay/replay_device.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace ostnav::server {
namespace {

namespace fs = std::filesystem;

class RecorderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("ostnav_recorder_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  RecordingConfig Config() const {
    RecordingConfig config;
    config.folder = dir_ / "recordings";  // created by the recorder
    return config;
  }

  fs::path dir_;
};

std::vector<TransformName> Publish() {
  return {TransformName::Parse("StylusTipToReference"), TransformName::Parse("ReferenceToTracker")};
}

// Frame i as the tracking server would publish it: seeded random poses, the stylus tip MISSING
// every 5th frame and OUT_OF_VOLUME every 13th.
PublishedFrame MakeFrame(std::uint64_t i, std::mt19937& random) {
  std::normal_distribution<double> normal(0.0, 1.0);
  PublishedFrame frame;
  frame.sequence = i + 1;
  frame.time_s = 50.0 + 0.0025 * static_cast<double>(i);
  frame.trigger = "ndi";
  for (const char* name : {"StylusTipToReference", "ReferenceToTracker"}) {
    PublishedTransform transform;
    transform.name = name;
    transform.pose.transform = FromRotationVector(
        Eigen::Vector3d(normal(random), normal(random), normal(random)),
        Eigen::Vector3d(100 * normal(random), 100 * normal(random), -1000 + 50 * normal(random)));
    transform.pose.status = PoseStatus::kOk;
    transform.pose.timestamp_s = frame.time_s - 0.001;
    frame.transforms.push_back(transform);
  }
  if (i % 5 == 2) frame.transforms[0].pose.status = PoseStatus::kMissing;
  if (i % 13 == 7) frame.transforms[0].pose.status = PoseStatus::kOutOfVolume;
  return frame;
}

template <typename Predicate>
bool WaitFor(Predicate done, double timeout_s = 20.0) {
  const double end = NowSeconds() + timeout_s;
  while (!done()) {
    if (NowSeconds() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

TEST_F(RecorderTest, RecordThenReplayGivesTheSameTransformsAndStatuses) {
  FrameBus bus;
  Recorder recorder(bus, Config(), Publish());
  const fs::path path = recorder.Start();
  EXPECT_EQ(path.parent_path(), dir_ / "recordings");
  EXPECT_EQ(path.filename().string().rfind("Recording_", 0), 0u) << path;
  EXPECT_TRUE(fs::exists(path));  // there from the start
  EXPECT_TRUE(recorder.recording());
  EXPECT_THROW(recorder.Start(), RecorderError);  // one recording at a time

  std::mt19937 random(3);
  std::vector<PublishedFrame> published;
  for (std::uint64_t i = 0; i < 300; ++i) {
    published.push_back(MakeFrame(i, random));
    bus.Publish(published.back());
  }
  const RecordingStatus status = recorder.Stop();
  EXPECT_FALSE(status.recording);
  EXPECT_EQ(status.frames_written, 300u);
  EXPECT_EQ(status.frames_dropped, 0u);
  EXPECT_EQ(status.files, std::vector<fs::path>{path});
  bus.Publish(MakeFrame(300, random));  // after Stop: not recorded

  // The file, frame by frame.
  const Sequence sequence = ReadSequenceFile(path);
  ASSERT_EQ(sequence.frames.size(), 300u);
  for (std::size_t i = 0; i < 300; ++i) {
    const SequenceFrame& frame = sequence.frames[i];
    EXPECT_EQ(frame.timestamp_s, published[i].time_s);
    EXPECT_EQ(frame.frame_number, static_cast<std::int64_t>(published[i].sequence));
    ASSERT_EQ(frame.transforms.size(), 2u);
    for (const PublishedTransform& transform : published[i].transforms) {
      const SequenceTransform* recorded = frame.FindTransform(transform.name);
      ASSERT_NE(recorded, nullptr);
      EXPECT_EQ(recorded->status, transform.pose.status);
      EXPECT_EQ(recorded->matrix, transform.pose.transform.matrix());  // shortest round trip
    }
  }

  // The replay device plays the same transforms and statuses back.
  ReplayDevice replay("replay", ReplayDeviceConfig{path, /*realtime=*/false, /*loop=*/false});
  std::mutex mutex;
  std::vector<DeviceFrame> replayed;
  replay.Start([&](const DeviceFrame& frame) {
    std::lock_guard lock(mutex);
    replayed.push_back(frame);
  });
  ASSERT_TRUE(WaitFor([&] { return !replay.Running(); }));
  replay.Stop();
  ASSERT_EQ(replayed.size(), 301u);  // and the final MISSING frame
  for (std::size_t i = 0; i < 300; ++i) {
    ASSERT_EQ(replayed[i].samples.size(), 2u);
    for (const LiveSample& sample : replayed[i].samples) {
      const PublishedTransform* original = published[i].Find(sample.transform_name);
      ASSERT_NE(original, nullptr) << sample.transform_name;
      EXPECT_EQ(sample.pose.status, original->pose.status) << "frame " << i;
      EXPECT_LT((sample.pose.transform.matrix() - original->pose.transform.matrix())
                    .cwiseAbs()
                    .maxCoeff(),
                1e-12)
          << "frame " << i;
    }
  }
}

TEST_F(RecorderTest, TheFileIsFlushedWhileRecording) {
  FrameBus bus;
  RecorderOptions options;
  options.flush_interval_s = 0.2;
  Recorder recorder(bus, Config(), Publish(), options);
  const fs::path path = recorder.Start({"ReferenceToTracker"}, "Flush");
  std::mt19937 random(5);
  for (std::uint64_t i = 0; i < 20; ++i) bus.Publish(MakeFrame(i, random));
  // Without stopping, the file on disk soon holds all 20 frames (a crash loses at most 0.2 s).
  EXPECT_TRUE(WaitFor([&] { return ReadSequenceFile(path).frames.size() == 20; }, 10.0));
  EXPECT_TRUE(recorder.recording());
  const Sequence partial = ReadSequenceFile(path);
  ASSERT_EQ(partial.frames.size(), 20u);
  ASSERT_EQ(partial.frames[0].transforms.size(), 1u);
  EXPECT_EQ(partial.frames[0].transforms[0].name, "ReferenceToTracker");
  recorder.Stop();
}

TEST_F(RecorderTest, AFullQueueDropsAndCounts) {
  FrameBus bus;
  RecorderOptions options;
  options.queue_frames = 4;
  Recorder recorder(bus, Config(), Publish(), options);
  const fs::path path = recorder.Start();
  std::mt19937 random(9);
  for (std::uint64_t i = 0; i < 2000; ++i) bus.Publish(MakeFrame(i, random));
  const RecordingStatus status = recorder.Stop();
  // Nothing is lost without being counted, and what was written is in the file.
  EXPECT_EQ(status.frames_written + status.frames_dropped, 2000u);
  EXPECT_GT(status.frames_written, 0u);
  EXPECT_EQ(ReadSequenceFile(path).frames.size(), status.frames_written);
}

TEST_F(RecorderTest, LongRecordingsAreSplitIntoParts) {
  FrameBus bus;
  RecorderOptions options;
  options.max_frames_per_file = 150;
  Recorder recorder(bus, Config(), Publish(), options);
  const fs::path path = recorder.Start();
  std::mt19937 random(11);
  std::vector<PublishedFrame> published;
  for (std::uint64_t i = 0; i < 400; ++i) {
    published.push_back(MakeFrame(i, random));
    bus.Publish(published.back());
  }
  const RecordingStatus status = recorder.Stop();
  EXPECT_EQ(status.frames_written, 400u);
  ASSERT_EQ(status.files.size(), 3u);
  EXPECT_EQ(status.files[0], path);
  EXPECT_NE(status.files[1].filename().string().find("_part2.igs.mha"), std::string::npos);
  EXPECT_NE(status.files[2].filename().string().find("_part3.igs.mha"), std::string::npos);
  std::size_t next = 0;
  for (const fs::path& part : status.files) {
    for (const SequenceFrame& frame : ReadSequenceFile(part).frames) {
      ASSERT_LT(next, published.size());
      EXPECT_EQ(frame.timestamp_s, published[next].time_s);  // in order, none lost
      ++next;
    }
  }
  EXPECT_EQ(next, 400u);
}

TEST_F(RecorderTest, BadRequestsAreRefusedWithTheReason) {
  FrameBus bus;
  Recorder recorder(bus, Config(), Publish());
  EXPECT_THROW(recorder.Start({"NotAName"}), RecorderError);
  EXPECT_THROW(recorder.Start({}, "bad prefix"), RecorderError);
  EXPECT_FALSE(recorder.recording());
  EXPECT_FALSE(recorder.Stop().recording);  // stopping when not recording is fine

  // A folder that cannot be created (a file is in the way).
  std::ofstream(dir_ / "file") << "x";
  RecordingConfig blocked;
  blocked.folder = dir_ / "file" / "sub";
  Recorder blocked_recorder(bus, blocked, Publish());
  try {
    blocked_recorder.Start();
    FAIL() << "expected RecorderError";
  } catch (const RecorderError& error) {
    EXPECT_NE(std::string(error.what()).find("recording folder"), std::string::npos);
  }

  // A name the frames do not publish is recorded INVALID, never OK.
  const fs::path path = recorder.Start({"HMDToTracker"});
  std::mt19937 random(1);
  bus.Publish(MakeFrame(0, random));
  recorder.Stop();
  const Sequence sequence = ReadSequenceFile(path);
  ASSERT_EQ(sequence.frames.size(), 1u);
  EXPECT_EQ(sequence.frames[0].transforms[0].status, PoseStatus::kInvalid);
}

}  // namespace
}  // namespace ostnav::server
