#include "igtl/tracking_data_message.h"

#include "igtl/byte_io.h"
#include "igtl/transform_message.h"

namespace ostnav::igtl {
namespace {

// Names in fixed char[] fields: no control characters, and they must fit.
void CheckName(std::string_view name, std::size_t size, std::string_view what, const char* field) {
  if (name.size() > size) {
    throw ProtocolError(std::string(what) + ": " + field + " '" + std::string(name) +
                        "' is longer than " + std::to_string(size) + " bytes");
  }
  for (const char c : name) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7F) {
      throw ProtocolError(std::string(what) + ": " + field + " has a control character");
    }
  }
}

}  // namespace

Message MakeTrackingDataMessage(std::string_view device_name,
                                const std::vector<TrackingDataElement>& elements,
                                std::uint64_t timestamp, std::uint16_t header_version) {
  Message message = MakeMessage(kTrackingDataType, device_name, timestamp, header_version);
  const std::string what = Describe(kTrackingDataType, device_name);
  message.content.reserve(kTrackingDataElementSize * elements.size());
  ByteWriter w(message.content);
  for (const TrackingDataElement& element : elements) {
    CheckName(element.name, kTrackingElementNameSize, what, "element name");
    w.FixedString(element.name, kTrackingElementNameSize);
    w.U8(static_cast<std::uint8_t>(element.type));
    w.U8(0);  // reserved
    WriteTransform12(w, element.tool_to_reference, what + " element '" + element.name + "'");
  }
  return message;
}

std::vector<TrackingDataElement> ReadTrackingDataMessage(const Message& message) {
  ExpectType(message, kTrackingDataType);
  const std::string what = Describe(message.type, message.device_name);
  if (message.content.size() % kTrackingDataElementSize != 0) {
    throw ProtocolError(what + ": content of " + std::to_string(message.content.size()) +
                        " bytes is not a whole number of 70-byte elements");
  }
  ByteReader r(message.content, what);
  std::vector<TrackingDataElement> elements(message.content.size() / kTrackingDataElementSize);
  for (TrackingDataElement& element : elements) {
    element.name = r.FixedString(kTrackingElementNameSize, "element name");
    CheckName(element.name, kTrackingElementNameSize, what, "element name");
    const std::uint8_t type = r.U8("element type");
    if (type < 1 || type > 4) {
      throw ProtocolError(what + " element '" + element.name + "': type " + std::to_string(type) +
                          " is not 1 to 4");
    }
    element.type = static_cast<TrackingElementType>(type);
    r.U8("reserved");
    element.tool_to_reference = ReadTransform12(r, what + " element '" + element.name + "'");
  }
  return elements;
}

Message MakeStartTrackingDataMessage(std::string_view device_name, const StartTrackingData& start,
                                     std::uint64_t timestamp, std::uint16_t header_version) {
  Message message = MakeMessage(kStartTrackingDataType, device_name, timestamp, header_version);
  CheckName(start.coordinate_name, kCoordinateNameSize,
            Describe(kStartTrackingDataType, device_name), "coordinate name");
  ByteWriter w(message.content);
  w.U32(start.resolution_ms);
  w.FixedString(start.coordinate_name, kCoordinateNameSize);
  return message;
}

StartTrackingData ReadStartTrackingDataMessage(const Message& message) {
  ExpectType(message, kStartTrackingDataType);
  ExpectContentSize(message, kStartTrackingDataContentSize);
  const std::string what = Describe(message.type, message.device_name);
  ByteReader r(message.content, what);
  StartTrackingData start;
  start.resolution_ms = r.U32("RESOLUTION");
  start.coordinate_name = r.FixedString(kCoordinateNameSize, "COORDINATE_NAME");
  CheckName(start.coordinate_name, kCoordinateNameSize, what, "coordinate name");
  return start;
}

Message MakeStopTrackingDataMessage(std::string_view device_name, std::uint64_t timestamp,
                                    std::uint16_t header_version) {
  return MakeMessage(kStopTrackingDataType, device_name, timestamp, header_version);
}

void ReadStopTrackingDataMessage(const Message& message) {
  ExpectType(message, kStopTrackingDataType);
  ExpectContentSize(message, 0);
}

Message MakeRtsTrackingDataMessage(std::string_view device_name, std::uint8_t status,
                                   std::uint64_t timestamp, std::uint16_t header_version) {
  Message message = MakeMessage(kRtsTrackingDataType, device_name, timestamp, header_version);
  message.content.push_back(status);
  return message;
}

std::uint8_t ReadRtsTrackingDataMessage(const Message& message) {
  ExpectType(message, kRtsTrackingDataType);
  ExpectContentSize(message, 1);
  return message.content[0];
}

}  // namespace ostnav::igtl
