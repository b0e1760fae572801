#include "igtl/image_message.h"

#include "igtl/byte_io.h"

#include <string>

namespace ostnav::igtl {
namespace {

// Values of the image header fields (igtl_image.h).
constexpr std::uint16_t kImageHeaderVersion = 1;
constexpr std::uint8_t kScalarUint8 = 3;
constexpr std::uint8_t kEndianBig = 1;
constexpr std::uint8_t kEndianLittle = 2;
constexpr std::uint8_t kCoordinateRas = 1;
constexpr std::uint8_t kCoordinateLps = 2;
constexpr int kMaxSize = 65535;  // SIZE fields are u16

std::string ScalarTypeName(std::uint8_t type) {
  switch (type) {
    case 2:
      return "int8";
    case 3:
      return "uint8";
    case 4:
      return "int16";
    case 5:
      return "uint16";
    case 6:
      return "int32";
    case 7:
      return "uint32";
    case 10:
      return "float32";
    case 11:
      return "float64";
    default:
      return "unknown";
  }
}

}  // namespace

Message MakeImageMessage(std::string_view device_name, const GreyImage& image,
                         std::uint64_t timestamp, std::uint16_t header_version) {
  const std::string what = Describe(kImageType, device_name);
  if (image.width < 1 || image.height < 1 || image.width > kMaxSize || image.height > kMaxSize) {
    throw ProtocolError(what + ": image size " + std::to_string(image.width) + "x" +
                        std::to_string(image.height) + " is not within 1..65535 per side");
  }
  const std::size_t pixel_count = static_cast<std::size_t>(image.width) * image.height;
  if (image.pixels.size() != pixel_count) {
    throw ProtocolError(what + ": " + std::to_string(image.pixels.size()) + " pixel bytes for a " +
                        std::to_string(image.width) + "x" + std::to_string(image.height) +
                        " image (" + std::to_string(pixel_count) + " expected)");
  }
  Message message = MakeMessage(kImageType, device_name, timestamp, header_version);
  message.content.reserve(kImageHeaderSize + pixel_count);
  ByteWriter w(message.content);
  w.U16(kImageHeaderVersion);
  w.U8(1);  // one component: grey
  w.U8(kScalarUint8);
  w.U8(kEndianBig);  // single bytes have no order; big is the protocol's own
  w.U8(kCoordinateLps);
  w.U16(static_cast<std::uint16_t>(image.width));
  w.U16(static_cast<std::uint16_t>(image.height));
  w.U16(1);
  // Directions scaled by the spacing (1 mm, identity), then the centre of the image (0).
  const float matrix[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
  for (float value : matrix) w.F32(value);
  for (int i = 0; i < 3; ++i) w.U16(0);  // sub-volume offset
  w.U16(static_cast<std::uint16_t>(image.width));
  w.U16(static_cast<std::uint16_t>(image.height));
  w.U16(1);
  w.Bytes(std::span<const std::uint8_t>(image.pixels));
  return message;
}

GreyImage ReadImageMessage(const Message& message) {
  ExpectType(message, kImageType);
  const std::string what = Describe(message.type, message.device_name);
  ByteReader r(message.content, what);
  const std::uint16_t version = r.U16("image header version");
  const std::uint8_t components = r.U8("number of components");
  const std::uint8_t scalar_type = r.U8("scalar type");
  const std::uint8_t endian = r.U8("endian");
  const std::uint8_t coordinate = r.U8("coordinate");
  std::uint16_t size[3];
  for (std::uint16_t& s : size) s = r.U16("size");
  for (int i = 0; i < 12; ++i) r.F32("matrix");
  std::uint16_t offset[3];
  for (std::uint16_t& o : offset) o = r.U16("sub-volume offset");
  std::uint16_t subvolume[3];
  for (std::uint16_t& s : subvolume) s = r.U16("sub-volume size");

  if (version != kImageHeaderVersion) {
    throw ProtocolError(what + ": image header version " + std::to_string(version) +
                        " (only 1 is defined)");
  }
  if (components != 1) {
    throw ProtocolError(what + ": " + std::to_string(components) +
                        " components per pixel; only grey images (1 component) are read");
  }
  if (scalar_type != kScalarUint8) {
    throw ProtocolError(what + ": scalar type " + std::to_string(scalar_type) + " (" +
                        ScalarTypeName(scalar_type) + "); only uint8 (3) images are read");
  }
  if (endian != kEndianBig && endian != kEndianLittle) {
    throw ProtocolError(what + ": endian " + std::to_string(endian) +
                        " is neither 1 (big) nor 2 (little)");
  }
  if (coordinate != kCoordinateRas && coordinate != kCoordinateLps) {
    throw ProtocolError(what + ": coordinate system " + std::to_string(coordinate) +
                        " is neither 1 (RAS) nor 2 (LPS)");
  }
  if (size[0] == 0 || size[1] == 0 || size[2] != 1) {
    throw ProtocolError(what + ": image size " + std::to_string(size[0]) + "x" +
                        std::to_string(size[1]) + "x" + std::to_string(size[2]) +
                        "; a 2-D image of at least one pixel (one slice) is expected");
  }
  if (offset[0] != 0 || offset[1] != 0 || offset[2] != 0 || subvolume[0] != size[0] ||
      subvolume[1] != size[1] || subvolume[2] != size[2]) {
    throw ProtocolError(what + ": a sub-volume (offset " + std::to_string(offset[0]) + "," +
                        std::to_string(offset[1]) + "," + std::to_string(offset[2]) + ", size " +
                        std::to_string(subvolume[0]) + "x" + std::to_string(subvolume[1]) + "x" +
                        std::to_string(subvolume[2]) + ") that is not the whole image");
  }
  const std::size_t pixel_count = static_cast<std::size_t>(size[0]) * size[1];
  if (r.remaining() != pixel_count) {
    throw ProtocolError(what + ": " + std::to_string(r.remaining()) + " pixel bytes for a " +
                        std::to_string(size[0]) + "x" + std::to_string(size[1]) + " uint8 image (" +
                        std::to_string(pixel_count) + " expected)");
  }
  GreyImage image;
  image.width = size[0];
  image.height = size[1];
  const auto pixels = r.Bytes(pixel_count, "pixels");
  image.pixels.assign(pixels.begin(), pixels.end());
  return image;
}

}  // namespace ostnav::igtl
