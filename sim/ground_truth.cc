#include "sim/ground_truth.h"

#include "core/pose_status.h"

namespace ostnav::sim {

SequenceFrame TruthFrame(const NdiDevice& device, std::int64_t k) {
  const Scenario& scenario = device.scenario();
  const double t = device.MeasurementTime(k);
  SequenceFrame frame;
  frame.timestamp_s = t;
  frame.unfiltered_timestamp_s = t;
  frame.frame_number = device.FrameNumberOf(k);
  for (std::size_t i = 0; i < scenario.tools.size(); ++i) {
    const SimulatedTool& tool = scenario.tools[i];
    const Rigid3 tool_to_tracker = scenario.ToolToTracker(i, t);
    std::vector<Eigen::Vector3d> markers;
    for (const Eigen::Vector3d& marker : tool.geometry.markers_mm) {
      markers.push_back(tool_to_tracker * marker);
    }
    SequenceTransform transform;
    transform.name = tool.name + "ToTracker";
    transform.matrix = tool_to_tracker.matrix();
    switch (ClassifyMarkers(scenario.tracker.volume, markers, tool.geometry.minimum_markers)) {
      case VolumeState::kInside:
        transform.status = PoseStatus::kOk;
        break;
      case VolumeState::kPartiallyOutside:
        transform.status = PoseStatus::kPartiallyOutOfVolume;
        break;
      case VolumeState::kOutside:
        transform.status = PoseStatus::kOutOfVolume;
        break;
    }
    if (tool.HiddenAt(t)) transform.status = PoseStatus::kMissing;
    frame.transforms.push_back(std::move(transform));
  }
  return frame;
}

GroundTruthWriter::GroundTruthWriter(const std::filesystem::path& path)
    : writer_(path, Sequence{}) {}

void GroundTruthWriter::RecordUpTo(const NdiDevice& device, double t_s) {
  const std::int64_t last = device.MeasurementIndexAt(t_s);
  for (; next_measurement_ <= last; ++next_measurement_) {
    writer_.Append(TruthFrame(device, next_measurement_));
  }
}

}  // namespace ostnav::sim
