// The replay device on real sequence files written here: every transform and status comes back
// frame by frame, the real-time pace follows the recorded timestamps (checked by frame counts
// and stamps, never by how fast the machine is), looping continues the clock, and a file that
// cannot be read is named in the error.
#include "server/devices/replay/replay_device.h"

#include "core/clock.h"
#include "core/rigid_transform.h"
#include "core/sequence_file.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <chrono>
#include <cmath>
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

class ReplayDeviceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("ostnav_replay_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
};

// A recording of `frames` frames `period_s` apart: StylusToTracker (random poses, every 7th
// frame MISSING, every 11th OUT_OF_VOLUME) and ReferenceToTracker (always OK). Seeded.
Sequence MakeRecording(int frames, double period_s) {
  std::mt19937 random(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  Sequence sequence;
  for (int i = 0; i < frames; ++i) {
    SequenceFrame frame;
    frame.timestamp_s = 100.0 + i * period_s;
    frame.frame_number = i;
    const Eigen::Vector3d rotation(normal(random), normal(random), normal(random));
    const Eigen::Vector3d translation(100 * normal(random), 100 * normal(random),
                                      -1000 + 100 * normal(random));
    const Rigid3 stylus = FromRotationVector(0.5 * rotation, translation);
    PoseStatus status = PoseStatus::kOk;
    if (i % 7 == 3) status = PoseStatus::kMissing;
    if (i % 11 == 5) status = PoseStatus::kOutOfVolume;
    frame.transforms.push_back({"StylusToTracker", stylus.matrix(), status});
    const Rigid3 reference =
        FromRotationVector(Eigen::Vector3d(0, 0.1, 0), Eigen::Vector3d(10, 20, -900 + i * 0.01));
    frame.transforms.push_back({"ReferenceToTracker", reference.matrix(), PoseStatus::kOk});
    sequence.frames.push_back(std::move(frame));
  }
  return sequence;
}

DeviceConfig ReplayConfig(const fs::path& file, bool realtime, bool loop) {
  DeviceConfig config;
  config.name = "replay";
  config.type = DeviceType::kReplay;
  config.replay = ReplayDeviceConfig{file, realtime, loop};
  return config;
}

// Collects delivered frames, with the process time at delivery.
struct FrameLog {
  std::mutex mutex;
  std::vector<DeviceFrame> frames;
  std::vector<double> delivered_s;

  DeviceFrameCallback Callback() {
    return [this](const DeviceFrame& frame) {
      const double now = NowSeconds();
      std::lock_guard lock(mutex);
      frames.push_back(frame);
      delivered_s.push_back(now);
    };
  }
  std::size_t size() {
    std::lock_guard lock(mutex);
    return frames.size();
  }
};

// Waits (bounded) until `done` holds.
template <typename Predicate>
bool WaitFor(Predicate done, double timeout_s = 20.0) {
  const double end = NowSeconds() + timeout_s;
  while (!done()) {
    if (NowSeconds() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

TEST_F(ReplayDeviceTest, DeliversEveryTransformAndStatusFrameByFrame) {
  const Sequence recording = MakeRecording(120, 0.01);
  const fs::path file = dir_ / "recording.igs.mha";
  WriteSequenceFile(file, recording);

  auto device = MakeReplayDevice(ReplayConfig(file, /*realtime=*/false, /*loop=*/false));
  const std::vector<LiveTransformSpec> live = device->LiveTransforms();
  ASSERT_EQ(live.size(), 2u);
  EXPECT_EQ(live[0].name, "StylusToTracker");
  EXPECT_EQ(live[1].name, "ReferenceToTracker");
  // Two recorded periods plus 50 ms.
  EXPECT_NEAR(live[0].validity_window_s, 2 * 0.01 + 0.05, 1e-9);
  EXPECT_NEAR(device->FrameRateHz(), 100.0, 1e-6);

  FrameLog log;
  device->Start(log.Callback());
  auto* replay = static_cast<ReplayDevice*>(device.get());
  ASSERT_TRUE(WaitFor([&] { return !device->Running(); }));
  EXPECT_TRUE(replay->finished());
  device->Stop();

  // Every recorded frame, then one frame with every transform MISSING.
  ASSERT_EQ(log.frames.size(), recording.frames.size() + 1);
  double previous_s = -1e300;
  for (std::size_t i = 0; i < recording.frames.size(); ++i) {
    const DeviceFrame& frame = log.frames[i];
    EXPECT_EQ(frame.device, "replay");
    ASSERT_EQ(frame.samples.size(), 2u);
    for (const LiveSample& sample : frame.samples) {
      const SequenceTransform* recorded = recording.frames[i].FindTransform(sample.transform_name);
      ASSERT_NE(recorded, nullptr);
      EXPECT_EQ(sample.pose.status, recorded->status) << "frame " << i;
      EXPECT_LT((sample.pose.transform.matrix() - recorded->matrix).cwiseAbs().maxCoeff(), 1e-12)
          << "frame " << i << " " << sample.transform_name;
      EXPECT_GT(sample.pose.timestamp_s, previous_s);  // as fast as possible: increasing stamps
    }
    previous_s = frame.samples[0].pose.timestamp_s;
  }
  for (const LiveSample& sample : log.frames.back().samples) {
    EXPECT_EQ(sample.pose.status, PoseStatus::kMissing);
  }
}

// Real time: frame i is stamped start + (t_i - t_0) exactly and is never delivered before that
// time. Lateness is bounded only loosely, by frame count: when the test looks, at most 10 frames
// (0.5 s at 20 Hz) are overdue, a bound a loaded 2-core machine keeps.
TEST_F(ReplayDeviceTest, RealTimeFollowsTheRecordedPace) {
  const double period_s = 0.05;
  const Sequence recording = MakeRecording(30, period_s);
  const fs::path file = dir_ / "pace.igs.mha";
  WriteSequenceFile(file, recording);
  ReplayDevice device("replay", ReplayDeviceConfig{file, /*realtime=*/true, /*loop=*/false});

  FrameLog log;
  const double before_start_s = NowSeconds();
  device.Start(log.Callback());
  // Looks at the count while it plays: never ahead of the recording, at most 10 frames behind.
  for (int look = 0; look < 5 && device.Running(); ++look) {
    std::this_thread::sleep_for(std::chrono::milliseconds(230));
    const double elapsed_s = NowSeconds() - before_start_s;
    const auto delivered = static_cast<double>(device.frames_delivered());
    const double due = std::min(30.0, std::floor(elapsed_s / period_s) + 1);
    EXPECT_LE(delivered, due + 1) << "ahead of the recording after " << elapsed_s << " s";
    EXPECT_GE(delivered, due - 10) << "behind the recording after " << elapsed_s << " s";
  }
  ASSERT_TRUE(WaitFor([&] { return !device.Running(); }));
  device.Stop();

  ASSERT_EQ(log.frames.size(), 31u);
  const double start_s = log.frames[0].samples[0].pose.timestamp_s;
  EXPECT_GE(start_s, before_start_s);
  for (std::size_t i = 0; i < 30; ++i) {
    const double expected_s = start_s + (recording.frames[i].timestamp_s - 100.0);
    EXPECT_NEAR(log.frames[i].samples[0].pose.timestamp_s, expected_s, 1e-6) << "frame " << i;
    EXPECT_NEAR(log.frames[i].host_receive_s, expected_s, 1e-6);
    // Never early.
    EXPECT_GE(log.delivered_s[i], expected_s - 1e-6) << "frame " << i << " early";
  }
}

TEST_F(ReplayDeviceTest, LoopsWithTheClockGoingOnAndStopsWithMissing) {
  const Sequence recording = MakeRecording(10, 0.01);
  const fs::path file = dir_ / "loop.igs.mha";
  WriteSequenceFile(file, recording);
  ReplayDevice device("replay", ReplayDeviceConfig{file, /*realtime=*/false, /*loop=*/true});
  FrameLog log;
  device.Start(log.Callback());
  ASSERT_TRUE(WaitFor([&] { return device.frames_delivered() >= 35; }));
  EXPECT_TRUE(device.Running());
  EXPECT_FALSE(device.finished());
  device.Stop();
  EXPECT_FALSE(device.Running());
  device.Stop();  // twice is fine

  const std::size_t count = log.frames.size();
  ASSERT_GE(count, 36u);
  for (std::size_t i = 1; i < count; ++i) {
    EXPECT_GT(log.frames[i].samples[0].pose.timestamp_s,
              log.frames[i - 1].samples[0].pose.timestamp_s);
  }
  // Pass 3, frame 4 is the recording's frame 4.
  EXPECT_EQ(log.frames[34].samples[0].pose.status, recording.frames[4].transforms[0].status);
  for (const LiveSample& sample : log.frames.back().samples) {
    EXPECT_EQ(sample.pose.status, PoseStatus::kMissing);
  }
}

TEST_F(ReplayDeviceTest, ANonRigidOkMatrixIsNotPassedOnAsOk) {
  Sequence recording = MakeRecording(3, 0.01);
  recording.frames[1].transforms[1].matrix(0, 0) = 2.0;  // a scaled "OK" rotation
  const fs::path file = dir_ / "bad_matrix.igs.mha";
  WriteSequenceFile(file, recording);
  ReplayDevice device("replay", ReplayDeviceConfig{file, false, false});
  FrameLog log;
  device.Start(log.Callback());
  ASSERT_TRUE(WaitFor([&] { return !device.Running(); }));
  device.Stop();
  ASSERT_EQ(log.frames.size(), 4u);
  EXPECT_EQ(log.frames[1].samples[1].pose.status, PoseStatus::kInvalid);
  EXPECT_EQ(log.frames[2].samples[1].pose.status, PoseStatus::kOk);
}

TEST_F(ReplayDeviceTest, AFileThatCannotBeReadIsNamed) {
  const fs::path missing = dir_ / "no_such_recording.igs.mha";
  try {
    MakeReplayDevice(ReplayConfig(missing, true, false));
    FAIL() << "expected ReplayError";
  } catch (const ReplayError& error) {
    EXPECT_NE(std::string(error.what()).find("no_such_recording.igs.mha"), std::string::npos)
        << error.what();
  }

  const fs::path garbage = dir_ / "garbage.igs.mha";
  std::ofstream(garbage) << "this is not a sequence file\n";
  try {
    ReplayDevice device("replay", ReplayDeviceConfig{garbage, true, false});
    FAIL() << "expected ReplayError";
  } catch (const ReplayError& error) {
    EXPECT_NE(std::string(error.what()).find("garbage.igs.mha"), std::string::npos) << error.what();
  }

  const fs::path empty = dir_ / "empty.igs.mha";
  WriteSequenceFile(empty, Sequence{});
  EXPECT_THROW(ReplayDevice("replay", ReplayDeviceConfig{empty, true, false}), ReplayError);

  DeviceConfig not_replay;
  not_replay.name = "ndi";
  EXPECT_THROW(MakeReplayDevice(not_replay), std::invalid_argument);
}

}  // namespace
}  // namespace ostnav::server
