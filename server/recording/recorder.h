#pragma once
// Records published transforms to PLUS sequence files (.igs.mha, readable by PLUS and 3D Slicer),
// with their statuses and timestamps, while the server runs.
//
//   Recorder recorder(server.bus(), *config.recording, config.publish);
//   auto path = recorder.Start();          // folder/Recording_20261213_052103.igs.mha
//   ...
//   RecordingSummary summary = recorder.Stop();
//
// The FrameBus callback (on the device thread) only copies the wanted transforms into a bounded
// queue; a writer thread appends them to a SequenceWriter and flushes it at least every
// flush_interval_s (the new frames appended, the frame count rewritten in place: see
// core/sequence_file.h), so a crash between flushes loses at most that much. A full queue drops
// the newest frame and counts it: tracking never waits for the disk.
//
// Each recorded frame: Timestamp = the frame's time (process clock, s), FrameNumber = the
// published frame's sequence number, and per transform "<Name>Transform" with
// "<Name>TransformStatus" (a name the frame does not publish is recorded INVALID).
//
// A file is closed and a new one (..._part2.igs.mha, ...) begun every max_frames_per_file
// frames: a flush costs the same at any length, but parts keep files of a long session small
// enough for other tools (and a damaged file loses one part, not the session).

#include "core/device_set_config.h"
#include "core/sequence_file.h"
#include "core/transform_name.h"
#include "server/frame_bus.h"

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace ostnav::server {

class RecorderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RecorderOptions {
  std::size_t queue_frames = 4096;          // frames waiting for the writer; newer ones are dropped
  double flush_interval_s = 0.5;            // at most this much is lost in a crash
  std::size_t max_frames_per_file = 20000;  // then a new part begins
};

struct RecordingStatus {
  bool recording = false;
  std::filesystem::path file;                // the part being written (or the last one written)
  std::vector<std::filesystem::path> files;  // every part of this recording
  std::vector<std::string> transforms;
  std::uint64_t frames_written = 0;  // appended to the file(s) (the last flush may be pending)
  std::uint64_t frames_dropped = 0;  // dropped from a full queue
};

class Recorder {
 public:
  // `config.folder` is where files go (created when recording starts); `config.transforms`, or
  // `publish` when that is empty, is the default set of transforms.
  Recorder(FrameBus& bus, RecordingConfig config, std::vector<TransformName> publish,
           RecorderOptions options = {});
  ~Recorder();  // Stop()
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Starts a new recording of `transforms` (the default set if empty) into a new file named
  // "<prefix>_<UTC date>_<time>.igs.mha" in the folder (with _2, _3, ... if that exists) and
  // returns its path. Throws RecorderError if already recording, a name is not FromToTo, or the
  // folder cannot be created.
  std::filesystem::path Start(const std::vector<std::string>& transforms = {},
                              const std::string& prefix = "Recording");
  // Stops, writes everything queued and flushes. Returns the summary (recording false). Safe to
  // call when not recording (returns the last summary).
  RecordingStatus Stop();

  bool recording() const;
  RecordingStatus Status() const;

 private:
  void OnFrame(const PublishedFrame& frame);
  void RunWriter();
  // Opens the next part; caller is the writer thread.
  void OpenPart();

  FrameBus& bus_;
  RecordingConfig config_;
  std::vector<std::string> default_transforms_;
  RecorderOptions options_;

  mutable std::mutex mutex_;  // guards everything below
  std::condition_variable wake_;
  bool recording_ = false;
  bool stopping_ = false;
  std::deque<SequenceFrame> queue_;
  RecordingStatus status_;
  std::filesystem::path base_path_;  // the first part's path

  std::unique_ptr<SequenceWriter> writer_;  // writer thread only
  std::size_t part_frames_ = 0;             // writer thread only
  std::thread writer_thread_;
  FrameBus::Subscription subscription_;
};

// "20261213_052103": the UTC date and time now, for file names.
std::string UtcFileStamp();

}  // namespace ostnav::server
