// Reading and writing a real PLUS recording (TransformInterpolationTest.igs.mha: 500 frames, two
// transforms, free text, zlib-compressed pixels), in memory. Reports ns_per_frame.
// And what a recorder's periodic flush costs as the recording grows (BM_RecorderFlush), and an
// image recording's (BM_ImageRecorderFlush).
#include "core/atomic_file.h"
#include "core/logging.h"
#include "core/sequence_file.h"

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace {

const std::string& RecordingBytes() {
  static const std::string bytes = ostnav::ReadFile(
      std::string(OSTNAV_SHARED_DIR) + "/data/plus/TestImages/TransformInterpolationTest.igs.mha");
  return bytes;
}

// Nanoseconds per frame: frames / 1e9 per iteration, as an inverted rate.
void ReportPerFrame(benchmark::State& state, std::size_t frames) {
  state.counters["ns_per_frame"] = benchmark::Counter(
      static_cast<double>(frames) * 1e-9,
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_ParseSequence(benchmark::State& state) {
  ostnav::SetLogLevel(ostnav::LogLevel::kError);  // the file's missing-status warning, every parse
  const std::string& bytes = RecordingBytes();
  std::size_t frames = 0;
  for (auto _ : state) {
    const ostnav::Sequence sequence = ostnav::ParseSequence(bytes, "bench");
    frames = sequence.frames.size();
    benchmark::DoNotOptimize(sequence.frames.data());
  }
  ReportPerFrame(state, frames);
}
BENCHMARK(BM_ParseSequence);

void BM_FormatSequence(benchmark::State& state) {
  ostnav::SetLogLevel(ostnav::LogLevel::kError);
  const ostnav::Sequence sequence = ostnav::ParseSequence(RecordingBytes(), "bench");
  ostnav::SequenceWriteOptions options;
  options.compress = state.range(0) != 0;
  for (auto _ : state) {
    const std::string written = ostnav::FormatSequence(sequence, options);
    benchmark::DoNotOptimize(written.data());
  }
  ReportPerFrame(state, sequence.frames.size());
}
BENCHMARK(BM_FormatSequence)->Arg(0)->Arg(1)->ArgName("compress");

// A frame as the server's recorder writes it: two transforms with their statuses.
ostnav::SequenceFrame RecordedFrame(std::size_t i) {
  ostnav::SequenceFrame frame;
  frame.timestamp_s = 1000.0 + 0.0025 * static_cast<double>(i);
  frame.frame_number = static_cast<std::int64_t>(i);
  for (const char* name : {"StylusTipToReference", "ReferenceToTracker"}) {
    ostnav::SequenceTransform t;
    t.name = name;
    t.matrix << 0.36, 0.48, -0.8, 12.5 + 1e-3 * static_cast<double>(i), -0.8, 0.6, 0, -41.25, 0.48,
        0.64, 0.6, -1503.125, 0, 0, 0, 1;
    t.status = ostnav::PoseStatus::kOk;
    frame.transforms.push_back(t);
  }
  return frame;
}

// One periodic flush of a recording that already holds `frames` frames: 200 new frames (0.5 s at
// 400 Hz), appended and flushed to a file in the temporary folder (synced to disk, as every
// flush is). The writer is rebuilt outside the timing whenever the recording has grown by 5 %,
// so the size stays near `frames`. Arg: frames already in the file.
void BM_RecorderFlush(benchmark::State& state) {
  const std::size_t frames = static_cast<std::size_t>(state.range(0));
  constexpr std::size_t kNewFrames = 200;
  const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                     ("ostnav_flush_bench_" + std::to_string(::getpid()) + ".mha");
  std::unique_ptr<ostnav::SequenceWriter> writer;
  const auto start_recording = [&] {
    writer = std::make_unique<ostnav::SequenceWriter>(path, ostnav::Sequence{});
    for (std::size_t i = 0; i < frames; ++i) writer->Append(RecordedFrame(i));
    writer->Flush();
  };
  start_recording();
  for (auto _ : state) {
    if (writer->frame_count() > frames + frames / 20) {
      state.PauseTiming();
      start_recording();
      state.ResumeTiming();
    }
    for (std::size_t i = 0; i < kNewFrames; ++i) {
      writer->Append(RecordedFrame(writer->frame_count()));
    }
    writer->Flush();
  }
  writer.reset();
  std::filesystem::remove(path);
  state.counters["file_MB"] =
      static_cast<double>(frames) *
      static_cast<double>(ostnav::FormatFrameFields(RecordedFrame(0), 0).size()) / 1e6;
}
BENCHMARK(BM_RecorderFlush)
    ->Arg(1000)
    ->Arg(100000)
    ->ArgName("frames")
    ->Unit(benchmark::kMillisecond);

// One periodic flush of an image recording (640 x 480 MET_UCHAR frames, 300 kB each) holding
// `frames` frames: 5 new frames appended and flushed. The writer is rebuilt outside the timing
// whenever the recording has grown by 5 frames over `frames`. Arg: frames already in the file.
void BM_ImageRecorderFlush(benchmark::State& state) {
  const std::size_t frames = static_cast<std::size_t>(state.range(0));
  constexpr std::size_t kNewFrames = 5;
  ostnav::Sequence header;
  header.pixels.width = 640;
  header.pixels.height = 480;
  const std::vector<std::uint8_t> image(640 * 480, 0x5a);
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() /
      ("ostnav_image_flush_bench_" + std::to_string(::getpid()) + ".mha");
  std::unique_ptr<ostnav::SequenceWriter> writer;
  const auto start_recording = [&] {
    writer = std::make_unique<ostnav::SequenceWriter>(path, header);
    for (std::size_t i = 0; i < frames; ++i) writer->Append(RecordedFrame(i), image);
    writer->Flush();
  };
  start_recording();
  for (auto _ : state) {
    if (writer->frame_count() > frames + kNewFrames) {
      state.PauseTiming();
      start_recording();
      state.ResumeTiming();
    }
    for (std::size_t i = 0; i < kNewFrames; ++i) {
      writer->Append(RecordedFrame(writer->frame_count()), image);
    }
    writer->Flush();
  }
  writer.reset();
  std::filesystem::remove(path);
  state.counters["file_MB"] = static_cast<double>(frames * image.size()) / 1e6;
}
BENCHMARK(BM_ImageRecorderFlush)
    ->Arg(10)
    ->Arg(100)
    ->ArgName("frames")
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
