// Parse cost of the tracking replies the driver decodes at the tracker's rate: one BX reply and
// one TX reply, each carrying 10 valid tools (reply option 0801), plus the encoders the simulator
// runs. Reported per reply (the time column), with bytes_per_second for the reply size.
//
//   build/bin/ndi_parse_bench --benchmark_counters_tabular=true
#include "ndi/bx_reply.h"
#include "ndi/tx_reply.h"

#include <benchmark/benchmark.h>

#include <random>

namespace {

using namespace ostnav;
using namespace ostnav::ndi;

TrackingReply TenTools() {
  std::mt19937 rng(10);
  std::uniform_real_distribution<double> unit(-1, 1), mm(-1000, 1000);
  TrackingReply reply;
  for (std::uint8_t handle = 1; handle <= 10; ++handle) {
    Rigid3 pose = Rigid3::Identity();
    pose.linear() = Eigen::Quaterniond(unit(rng), unit(rng), unit(rng), unit(rng))
                        .normalized()
                        .toRotationMatrix();
    pose.translation() = Eigen::Vector3d(mm(rng), mm(rng), mm(rng) - 1500);
    reply.handles.push_back(ValidRecord(handle, pose, 0.12, 0x31, 1000u + handle));
  }
  return reply;
}

void BM_DecodeBx10Tools(benchmark::State& state) {
  const std::vector<std::uint8_t> bytes = EncodeBxReply(TenTools());
  for (auto _ : state) {
    Result<TrackingReply> reply = DecodeBxReply(bytes);
    benchmark::DoNotOptimize(reply);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
  state.counters["reply_bytes"] = static_cast<double>(bytes.size());
}
BENCHMARK(BM_DecodeBx10Tools);

void BM_DecodeTx10Tools(benchmark::State& state) {
  const std::string frame = EncodeTxReply(TenTools());
  for (auto _ : state) {
    Result<TrackingReply> reply = DecodeTxReply(frame);
    benchmark::DoNotOptimize(reply);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * frame.size()));
  state.counters["reply_bytes"] = static_cast<double>(frame.size());
}
BENCHMARK(BM_DecodeTx10Tools);

// Rejecting a corrupt reply must be cheap too: a flipped byte in the BX body.
void BM_RejectCorruptBx10Tools(benchmark::State& state) {
  std::vector<std::uint8_t> bytes = EncodeBxReply(TenTools());
  bytes[40] ^= 0x01;
  for (auto _ : state) {
    Result<TrackingReply> reply = DecodeBxReply(bytes);
    benchmark::DoNotOptimize(reply);
  }
}
BENCHMARK(BM_RejectCorruptBx10Tools);

void BM_EncodeBx10Tools(benchmark::State& state) {
  const TrackingReply reply = TenTools();
  for (auto _ : state) {
    std::vector<std::uint8_t> bytes = EncodeBxReply(reply);
    benchmark::DoNotOptimize(bytes);
  }
}
BENCHMARK(BM_EncodeBx10Tools);

void BM_EncodeTx10Tools(benchmark::State& state) {
  const TrackingReply reply = TenTools();
  for (auto _ : state) {
    std::string frame = EncodeTxReply(reply);
    benchmark::DoNotOptimize(frame);
  }
}
BENCHMARK(BM_EncodeTx10Tools);

}  // namespace

BENCHMARK_MAIN();
