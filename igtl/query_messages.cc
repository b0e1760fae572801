#include "igtl/query_messages.h"

#include <algorithm>

namespace ostnav::igtl {

bool IsEmptyQueryType(std::string_view type) {
  return std::find(kEmptyQueryTypes.begin(), kEmptyQueryTypes.end(), type) !=
         kEmptyQueryTypes.end();
}

Message MakeQueryMessage(std::string_view type, std::string_view device_name,
                         std::uint64_t timestamp, std::uint16_t header_version) {
  if (!IsEmptyQueryType(type)) {
    throw ProtocolError("'" + std::string(type) + "' is not a GET_ request with an empty body");
  }
  return MakeMessage(type, device_name, timestamp, header_version);
}

void CheckQueryMessage(const Message& message) {
  if (!IsEmptyQueryType(message.type)) {
    throw ProtocolError(Describe(message.type, message.device_name) +
                        " is not a GET_ request with an empty body");
  }
  ExpectContentSize(message, 0);
}

}  // namespace ostnav::igtl
