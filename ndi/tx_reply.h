#pragma once
// The TX reply (ASCII tracking data, API Guide pp.146-157; shared/ref/ndi-combined-api.md §3).
//
//   <nn handles> { <hh handle> <record> LF }*  [<option 1000 strays>]  <ssss system status> CRC CR
//
// A record is a pose (Q0 Qx Qy Qz as sign + 5 digits = ±X.XXXX; Tx Ty Tz as sign + 6 digits =
// ±XXXX.XX mm; error ±X.XXXX mm; 8 hex port status; 8 hex frame number: 69 characters with the
// handle), or MISSING + port status + frame number, or the bare word DISABLED. The strays of
// option 1000 are a 2-hex count, one hex digit of out-of-volume flags per 4 markers (marker 1 is
// bit 0 of the right-most digit), and x y z (3 x 7 characters) for each in-volume marker, or for
// every marker when option 0800 is set too.
//
// Resolution: quaternion components 1e-4, positions 0.01 mm, error 1e-4 mm.

#include "ndi/decode_error.h"
#include "ndi/tracking_reply.h"

#include <cstdint>
#include <string>
#include <string_view>

namespace ostnav::ndi {

// Decodes a whole TX reply frame (text, CRC, CR) sent for `reply_option` (the option of the TX
// command; 0 means 0001, as on the device). A bad CRC, a truncated frame, a field that does not
// parse, a quaternion that is not unit, or trailing characters are errors, never a pose. ERRORxx
// is kDeviceError. Options 0002, 0004 and 0008 are kUnsupported. UNOCCUPIED, which some firmware
// sends in place of a record, decodes as a disabled record (ndicapi and MITK do the same).
Result<TrackingReply> DecodeTxReply(std::string_view frame,
                                    std::uint16_t reply_option = reply_option::kDefault);

// Device side (simulator): formats `reply` byte-exact as the device does, with CRC and CR.
// Values are rounded to the format's resolution. Throws RefusedInput for a value that does not fit
// its field (|t| >= 10000 mm, a stray count over 255, an out-of-volume stray without a position
// when 0800 is set, an unsupported option) or more than 255 handles.
std::string EncodeTxReply(const TrackingReply& reply,
                          std::uint16_t reply_option = reply_option::kDefault);

}  // namespace ostnav::ndi
