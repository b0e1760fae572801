// OpenIGTLink codec speed: a PLUS-style TRANSFORM (v3 header, three metadata entries) encoded
// and decoded per message, the stream decoder on a burst of such messages, and CRC64 throughput.
#include "igtl/crc64.h"
#include "igtl/plus_transform.h"
#include "igtl/stream_decoder.h"

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

namespace {

using namespace ostnav;
using namespace ostnav::igtl;

const Rigid3 kPose = FromRotationVector(Eigen::Vector3d(0.2, -0.4, 1.1), {12.5, -40.25, 1500});

// Server side: build and encode into a reused buffer.
void BM_EncodePlusTransform(benchmark::State& state) {
  std::vector<std::uint8_t> wire;
  for (auto _ : state) {
    wire.clear();
    AppendEncoded(MakePlusTransformMessage("StylusTipToReference", kPose, PoseStatus::kOk,
                                           0x6000000080000000ULL, kHeaderVersion2),
                  wire);
    benchmark::DoNotOptimize(wire.data());
  }
  state.counters["bytes_per_message"] = static_cast<double>(wire.size());
}
BENCHMARK(BM_EncodePlusTransform);

// Client side: decode the wire bytes (CRC, framing, metadata) and read name, matrix and status.
void BM_DecodePlusTransform(benchmark::State& state) {
  const std::vector<std::uint8_t> wire = Encode(MakePlusTransformMessage(
      "StylusTipToReference", kPose, PoseStatus::kOk, 0x6000000080000000ULL, kHeaderVersion2));
  for (auto _ : state) {
    const ReceivedTransform received = ReadPlusTransformMessage(Decode(wire));
    benchmark::DoNotOptimize(received.from_to_to.data());
  }
}
BENCHMARK(BM_DecodePlusTransform);

void BM_EncodeDecodePlusTransform(benchmark::State& state) {
  std::vector<std::uint8_t> wire;
  for (auto _ : state) {
    wire.clear();
    AppendEncoded(MakePlusTransformMessage("StylusTipToReference", kPose, PoseStatus::kOk,
                                           0x6000000080000000ULL, kHeaderVersion2),
                  wire);
    const ReceivedTransform received = ReadPlusTransformMessage(Decode(wire));
    benchmark::DoNotOptimize(received.from_to_to.data());
  }
}
BENCHMARK(BM_EncodeDecodePlusTransform);

// 400 messages (10 tools at 400 Hz for 0.1 s) fed in 1500-byte chunks, as TCP segments arrive.
void BM_StreamDecodePlusTransforms(benchmark::State& state) {
  std::vector<std::uint8_t> stream;
  for (int i = 0; i < 400; ++i) {
    AppendEncoded(MakePlusTransformMessage("Tool" + std::to_string(i % 10) + "ToReference", kPose,
                                           PoseStatus::kOk, 0, kHeaderVersion2),
                  stream);
  }
  for (auto _ : state) {
    StreamDecoder decoder;
    std::size_t messages = 0;
    for (std::size_t at = 0; at < stream.size(); at += 1500) {
      decoder.Feed(std::span(stream).subspan(at, std::min<std::size_t>(1500, stream.size() - at)));
      while (auto item = decoder.Next()) messages += std::holds_alternative<Message>(*item);
    }
    if (messages != 400) state.SkipWithError("stream decoder lost messages");
  }
  state.SetItemsProcessed(state.iterations() * 400);
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(stream.size()));
}
BENCHMARK(BM_StreamDecodePlusTransforms);

void BM_Crc64(benchmark::State& state) {
  std::vector<std::uint8_t> data(static_cast<std::size_t>(state.range(0)));
  std::mt19937 rng(1);
  for (auto& b : data) b = static_cast<std::uint8_t>(rng());
  for (auto _ : state) benchmark::DoNotOptimize(Crc64(data));
  state.SetBytesProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_Crc64)->Arg(48)->Arg(1 << 12)->Arg(1 << 20);

}  // namespace

BENCHMARK_MAIN();
