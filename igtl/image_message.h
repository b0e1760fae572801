#pragma once
// IMAGE: a 2-D or 3-D image with its geometry, as OpenIGTLink defines it. ostnav uses it for the
// camera frames the virtual operating room streams to the server (one 8-bit grey frame per
// message, DEVICE_NAME the camera's name, the header timestamp the exposure time), and any PLUS
// or Slicer peer can read or send it.
//
// Content: a 72-byte image header, then the pixels (row-major, x fastest):
//   VERSION u16 (1) | NUM_COMPONENTS u8 | SCALAR_TYPE u8 (3 = uint8, 5 = uint16, ...) |
//   ENDIAN u8 (1 big, 2 little) | COORD u8 (1 RAS, 2 LPS) | SIZE u16 x 3 (columns, rows, slices) |
//   MATRIX float32 x 12 (tx ty tz | sx sy sz | nx ny nz | px py pz: the directions scaled by the
//   spacing, then the image centre) | SUBVOL_OFFSET u16 x 3 | SUBVOL_SIZE u16 x 3
// then SUBVOL_SIZE product x NUM_COMPONENTS x scalar bytes of pixels.

#include "igtl/message.h"

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

namespace ostnav::igtl {

inline constexpr std::string_view kImageType = "IMAGE";
inline constexpr std::size_t kImageHeaderSize = 72;

// A grey 8-bit image, what cameras send (the only pixel kind ostnav reads; other scalar types
// and component counts are refused with the reason).
struct GreyImage {
  int width = 0;                     // columns
  int height = 0;                    // rows
  std::vector<std::uint8_t> pixels;  // row-major, width * height bytes
};

// Pixel spacing 1, identity directions, origin at the image centre (a camera frame has no
// patient geometry). Throws ProtocolError if the size is 0, above 65535, or pixels has the wrong
// length.
Message MakeImageMessage(std::string_view device_name, const GreyImage& image,
                         std::uint64_t timestamp = 0,
                         std::uint16_t header_version = kHeaderVersion1);

// Throws ProtocolError unless the message is an IMAGE of one 8-bit component, one slice, whose
// sub-volume is the whole image and whose content length matches exactly. Either endianness.
GreyImage ReadImageMessage(const Message& message);

}  // namespace ostnav::igtl
