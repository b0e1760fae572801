#pragma once
// GET_ requests: empty bodies that ask the peer to send one message of the matching type
// (GET_TRANS -> TRANSFORM, GET_STATUS -> STATUS, ...), the device name saying which one.
// These are the requests protocol v2 defines with an empty body (GET_BIND carries a body and
// is not among them).

#include "igtl/message.h"

#include <array>
#include <cstdint>
#include <string_view>

namespace ostnav::igtl {

inline constexpr std::array<std::string_view, 10> kEmptyQueryTypes = {
    "GET_TRANS",   "GET_STATUS", "GET_IMAGE",  "GET_POINT",   "GET_TRAJ",
    "GET_IMGMETA", "GET_LBMETA", "GET_COLORT", "GET_CAPABIL", "GET_POLYDATA"};

bool IsEmptyQueryType(std::string_view type);

// Throws ProtocolError if `type` is not one of kEmptyQueryTypes.
Message MakeQueryMessage(std::string_view type, std::string_view device_name = {},
                         std::uint64_t timestamp = 0,
                         std::uint16_t header_version = kHeaderVersion1);
// Throws ProtocolError unless the message is one of kEmptyQueryTypes with empty content.
void CheckQueryMessage(const Message& message);

}  // namespace ostnav::igtl
