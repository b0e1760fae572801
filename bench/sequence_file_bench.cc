// Reading and writing a real PLUS recording (TransformInterpolationTest.igs.mha: 500 frames, two
// transforms, free text, zlib-compressed pixels), in memory. Reports ns_per_frame.
#include "core/atomic_file.h"
#include "core/logging.h"
#include "core/sequence_file.h"

#include <benchmark/benchmark.h>

#include <string>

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

}  // namespace

BENCHMARK_MAIN();
