#pragma once
// Reply framing, both directions.
//
// Host side: find where one reply ends in a byte stream (ASCII replies end in CR; binary replies
// start C4 A5 and give their length in a 6-byte header), then verify an ASCII reply's CRC and
// classify it as data, OKAY, WARNING[xx] or ERRORxx. An ERRORxx reply is returned as a
// DecodeError of kind kDeviceError carrying the code, so callers handle device errors in the same
// place as corrupt replies.
//
// Device side (simulator): append the CRC and CR to a reply text.

#include "ndi/decode_error.h"
#include "ndi/device_error.h"

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace ostnav::ndi {

// The first two bytes of every binary reply (start sequence 0xA5C4, little-endian).
inline constexpr std::uint8_t kBinaryStart0 = 0xC4;
inline constexpr std::uint8_t kBinaryStart1 = 0xA5;

// Length of the first complete reply at the start of `stream` (ASCII: through its CR; binary:
// header + body + CRC), or 0 if more bytes are needed. A stream that starts C4 but not C4 A5
// (kMalformed), or a binary header whose CRC fails (kBadCrc), is an error: the stream has lost its
// framing and the caller should flush and resynchronise. Only the header is checked here; the
// decoders check the rest.
Result<std::size_t> CompleteReplyLength(std::span<const std::uint8_t> stream);

enum class ReplyWord {
  kData,     // anything else: the command's reply data
  kOkay,     // "OKAY"
  kWarning,  // "WARNING" (code 0) or "WARNINGxx"
};

struct AsciiReply {
  std::string_view text;  // the reply without CRC and CR; points into the frame passed in
  ReplyWord word = ReplyWord::kData;
  int warning_code = 0;  // xx of WARNINGxx; 0 for the bare WARNING
};

// Verifies a whole ASCII reply frame (text, 4 hex CRC digits, CR). Errors: kTruncated when the CR
// or CRC is missing, kMalformed for a CR inside the text or non-hex CRC digits, kBadCrc, and
// kDeviceError for ERRORxx (device_code = xx, message = "ERROR0C: command not valid ...").
Result<AsciiReply> DecodeAsciiReply(std::string_view frame);

// As DecodeAsciiReply, but the reply must be OKAY or a warning (the reply to INIT, PINIT, PENA,
// TSTART...); data is kMalformed. The result's word is kOkay or kWarning.
Result<AsciiReply> DecodeOkayReply(std::string_view frame);

// Device side: text + CRC + CR ("OKAY" -> "OKAYA896\r"). The text must not contain CR.
std::string FormatAsciiReply(std::string_view text);
// "ERROR0C" + CRC + CR.
std::string FormatErrorReply(DeviceError error);

}  // namespace ostnav::ndi
