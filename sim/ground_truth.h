#pragma once
// The ground truth of a simulated tracker run: for every measurement the device makes, the true
// ToolToTracker of every scenario tool, as a PLUS sequence file (core/sequence_file.h). Each
// frame carries the device's frame number and scenario time; the status is OK when the tool was
// visible and inside the measurement volume, MISSING when hidden by a dropout, OUT_OF_VOLUME or
// PARTIALLY_OUT_OF_VOLUME otherwise; the matrix is the true pose in every case.

#include "core/sequence_file.h"
#include "sim/ndi_device.h"

#include <cstdint>
#include <filesystem>

namespace ostnav::sim {

class GroundTruthWriter {
 public:
  explicit GroundTruthWriter(const std::filesystem::path& path);

  // Appends every measurement of `device` up to scenario time t_s not yet written.
  void RecordUpTo(const NdiDevice& device, double t_s);
  void Flush() const { writer_.Flush(); }
  std::size_t frame_count() const { return writer_.frame_count(); }

 private:
  SequenceWriter writer_;
  std::int64_t next_measurement_ = 0;
};

// The frame of measurement k (exposed for tests).
SequenceFrame TruthFrame(const NdiDevice& device, std::int64_t k);

}  // namespace ostnav::sim
