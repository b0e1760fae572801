#pragma once
// The BX reply (binary tracking data, API Guide pp.47-57; shared/ref/ndi-combined-api.md §4).
// Every multi-byte field is little-endian.
//
//   C4 A5 | uint16 body length | uint16 CRC of the 4 bytes before it |
//   body: uint8 handle count, per handle { uint8 handle, uint8 status (01 valid, 02 missing,
//         04 disabled), valid: 8 x float32 (Q0 Qx Qy Qz Tx Ty Tz Error) + uint32 port status +
//         uint32 frame; missing: port status + frame; disabled: nothing },
//         [option 1000: uint8 count, ceil(count/8) out-of-volume bytes (marker 1 is bit 0 of the
//         first byte), 3 x float32 per marker], uint16 system status |
//   uint16 CRC of the body
//
// Resolution: float32 (about 1e-7 relative).

#include "ndi/decode_error.h"
#include "ndi/tracking_reply.h"

#include <cstdint>
#include <span>
#include <vector>

namespace ostnav::ndi {

// Decodes exactly one BX reply. Errors: kTruncated when fewer bytes than the header says,
// kMalformed for a wrong start sequence, a body length that disagrees with its contents, bytes
// after the reply, an unknown handle status, a non-finite number or a non-unit quaternion;
// kBadCrc for either CRC; kDeviceError when the device answered ERRORxx (an ASCII reply, as it
// does to a BX sent outside Tracking mode); kUnsupported for options 0002, 0004 and 0008.
Result<TrackingReply> DecodeBxReply(std::span<const std::uint8_t> bytes,
                                    std::uint16_t reply_option = reply_option::kDefault);

// Device side (simulator): the reply bytes with both CRCs. Throws RefusedInput for more than 255
// handles or strays, a stray without a position, a body over 65535 bytes or an unsupported option.
std::vector<std::uint8_t> EncodeBxReply(const TrackingReply& reply,
                                        std::uint16_t reply_option = reply_option::kDefault);

}  // namespace ostnav::ndi
