#include "server/network/frame_encoding.h"

#include "core/clock.h"
#include "igtl/plus_transform.h"
#include "igtl/tracking_data_message.h"

#include <memory>

namespace ostnav::server {
namespace {

std::size_t Slot(std::uint16_t header_version) {
  return header_version == igtl::kHeaderVersion2 ? 1 : 0;
}

// The pose's measurement time; the frame's time for a pose that never had one.
double MeasurementTime(const PublishedTransform& t, const PublishedFrame& frame) {
  return t.pose.timestamp_s > 0 ? t.pose.timestamp_s : frame.time_s;
}

}  // namespace

std::uint64_t WireTimestamp(double process_s) {
  return ToIgtlTimestamp(UnixSecondsFromProcessSeconds(process_s));
}

const SharedBytes& FrameEncoding::Transforms(std::uint16_t header_version) {
  SharedBytes& slot = transforms_[Slot(header_version)];
  if (slot) return slot;
  auto bytes = std::make_shared<std::vector<std::uint8_t>>();
  bytes->reserve(frame_.transforms.size() * 160);
  for (const PublishedTransform& t : frame_.transforms) {
    if (header_version == igtl::kHeaderVersion1 && !t.pose.ok()) continue;  // see the header
    try {
      igtl::AppendEncoded(
          igtl::MakePlusTransformMessage(t.name, t.pose.transform, t.pose.status,
                                         WireTimestamp(MeasurementTime(t, frame_)), header_version),
          *bytes);
    } catch (const igtl::ProtocolError& e) {
      problems_.push_back(e.what());
    }
  }
  slot = std::move(bytes);
  return slot;
}

const SharedBytes& FrameEncoding::TrackingData(std::uint16_t header_version) {
  SharedBytes& slot = tracking_data_[Slot(header_version)];
  if (slot) return slot;
  std::vector<igtl::TrackingDataElement> elements;
  igtl::Metadata metadata;
  for (const PublishedTransform& t : frame_.transforms) {
    if (t.pose.ok()) {
      igtl::TrackingDataElement element;
      element.name = t.name.substr(0, igtl::kTrackingElementNameSize);
      element.type = igtl::TrackingElementType::k6D;
      element.tool_to_reference = t.pose.transform.matrix();
      elements.push_back(std::move(element));
    }
    if (header_version == igtl::kHeaderVersion2 && !t.name.empty()) {
      std::string key = t.name;
      key += "Status";
      metadata.Set(key, ToString(t.pose.status));
    }
  }
  std::string device_name = "TDATA_";
  device_name += std::to_string(elements.size());
  device_name += "Elem";
  auto bytes = std::make_shared<std::vector<std::uint8_t>>();
  try {
    igtl::Message message = igtl::MakeTrackingDataMessage(
        device_name, elements, WireTimestamp(frame_.time_s), header_version);
    message.metadata = std::move(metadata);
    igtl::AppendEncoded(message, *bytes);
  } catch (const igtl::ProtocolError& e) {
    problems_.push_back(e.what());
    bytes->clear();
  }
  slot = std::move(bytes);
  return slot;
}

}  // namespace ostnav::server
