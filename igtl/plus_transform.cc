#include "igtl/plus_transform.h"

#include "igtl/transform_message.h"

namespace ostnav::igtl {

Message MakePlusTransformMessage(std::string_view transform_name, const Rigid3& from_to_to,
                                 PoseStatus status, std::uint64_t timestamp,
                                 std::uint16_t header_version) {
  if (transform_name.empty()) throw ProtocolError("a PLUS TRANSFORM needs a transform name");
  Message message = MakeTransformMessage(transform_name.substr(0, kDeviceNameSize),
                                         from_to_to.matrix(), timestamp, header_version);
  if (header_version == kHeaderVersion2) {
    message.metadata.Set(kMetadataDeviceName, transform_name);
    message.metadata.Set(kMetadataTransformStatus, ToString(status));
    message.metadata.Set(kMetadataTransformValid, status == PoseStatus::kOk ? "true" : "false");
  }
  return message;
}

ReceivedTransform ReadPlusTransformMessage(const Message& message) {
  ReceivedTransform received;
  received.from_to_to = ReadTransformMessage(message);
  received.timestamp = message.timestamp;
  const MetadataEntry* full_name = message.metadata.Find(kMetadataDeviceName);
  received.name = full_name ? full_name->value : message.device_name;

  const std::string what = Describe(message.type, message.device_name);
  const MetadataEntry* status = message.metadata.Find(kMetadataTransformStatus);
  const MetadataEntry* valid = message.metadata.Find(kMetadataTransformValid);
  if (status) {
    const std::optional<PoseStatus> parsed = PoseStatusFromString(status->value);
    if (!parsed) {
      throw ProtocolError(what + ": TransformStatus '" + status->value + "' is not a known status");
    }
    received.status = *parsed;
  }
  if (valid) {
    if (valid->value != "true" && valid->value != "false") {
      throw ProtocolError(what + ": TransformValid '" + valid->value +
                          "' is not 'true' or 'false'");
    }
    const bool is_valid = valid->value == "true";
    if (status && is_valid != (received.status == PoseStatus::kOk)) {
      throw ProtocolError(what + ": TransformValid '" + valid->value +
                          "' contradicts TransformStatus '" + status->value + "'");
    }
    if (!status && !is_valid) received.status = PoseStatus::kInvalid;
  }
  return received;
}

}  // namespace ostnav::igtl
