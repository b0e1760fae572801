// IMAGE messages (igtl/image_message.h): 8-bit grey camera frames, byte-compatible with Debian's
// libopenigtlink 1.11 (an independent implementation, the oracle), and bad images refused with
// the reason.
#include "igtl/image_message.h"

#include "igtl/crc64.h"
#include "igtl/message.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <igtlImageMessage.h>
#include <igtlMessageHeader.h>
#include <igtl_header.h>

#include <cstring>
#include <random>
#include <vector>

namespace ostnav::igtl {
namespace {

using Bytes = std::vector<std::uint8_t>;
using ::testing::HasSubstr;

constexpr std::uint32_t kSeconds = 1765590000;
constexpr std::uint32_t kFraction = 0x12345678;
constexpr std::uint64_t kTimestamp = (std::uint64_t{kSeconds} << 32) | kFraction;

GreyImage RandomImage(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> grey(0, 255);
  GreyImage image;
  image.width = width;
  image.height = height;
  image.pixels.resize(static_cast<std::size_t>(width) * height);
  for (std::uint8_t& p : image.pixels) p = static_cast<std::uint8_t>(grey(rng));
  return image;
}

// The library's IMAGE of the same pixels with the geometry MakeImageMessage writes (spacing 1,
// identity directions, centre 0, LPS, big endian).
::igtl::ImageMessage::Pointer LibraryImage(const GreyImage& image, const char* name) {
  auto message = ::igtl::ImageMessage::New();
  message->SetDeviceName(name);
  message->SetTimeStamp(kSeconds, kFraction);
  message->SetDimensions(image.width, image.height, 1);
  message->SetSpacing(1.0f, 1.0f, 1.0f);
  message->SetScalarType(::igtl::ImageMessage::TYPE_UINT8);
  message->SetNumComponents(1);
  message->SetEndian(::igtl::ImageMessage::ENDIAN_BIG);
  message->SetCoordinateSystem(::igtl::ImageMessage::COORDINATE_LPS);
  message->SetOrigin(0.0f, 0.0f, 0.0f);
  float normals[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  message->SetNormals(normals);
  message->AllocateScalars();
  std::memcpy(message->GetScalarPointer(), image.pixels.data(), image.pixels.size());
  return message;
}

Bytes Packed(::igtl::MessageBase* message) {
  message->Pack();
  const auto* p = static_cast<const std::uint8_t*>(message->GetPackPointer());
  return Bytes(p, p + message->GetPackSize());
}

TEST(ImageMessage, RoundTripsAGreyImageAndItsHeaderFields) {
  const GreyImage image = RandomImage(64, 48, 1);
  const Message message = MakeImageMessage("CamA", image, kTimestamp);
  EXPECT_EQ(message.type, "IMAGE");
  EXPECT_EQ(message.device_name, "CamA");
  EXPECT_EQ(message.content.size(), kImageHeaderSize + 64 * 48);
  const Message decoded = Decode(Encode(message));
  EXPECT_EQ(decoded.timestamp, kTimestamp);
  const GreyImage back = ReadImageMessage(decoded);
  EXPECT_EQ(back.width, 64);
  EXPECT_EQ(back.height, 48);
  EXPECT_EQ(back.pixels, image.pixels);
}

TEST(ImageMessage, HeaderVersion2CarriesTheSameImage) {
  const GreyImage image = RandomImage(17, 5, 2);
  Message message = MakeImageMessage("CamB", image, kTimestamp, kHeaderVersion2);
  message.metadata.Set("Camera", "CamB");
  const GreyImage back = ReadImageMessage(Decode(Encode(message)));
  EXPECT_EQ(back.pixels, image.pixels);
}

TEST(ImageMessage, LibraryUnpacksOurBytesWithItsCrcCheck) {
  const GreyImage image = RandomImage(320, 240, 3);
  const Bytes ours = Encode(MakeImageMessage("CamA", image, kTimestamp));

  auto header = ::igtl::MessageHeader::New();
  header->InitPack();
  std::memcpy(header->GetPackPointer(), ours.data(), IGTL_HEADER_SIZE);
  ASSERT_TRUE(header->Unpack() & ::igtl::MessageHeader::UNPACK_HEADER);
  auto library = ::igtl::ImageMessage::New();
  library->SetMessageHeader(header);
  library->AllocatePack();
  ASSERT_EQ(static_cast<std::size_t>(library->GetPackBodySize()), ours.size() - IGTL_HEADER_SIZE);
  std::memcpy(library->GetPackBodyPointer(), ours.data() + IGTL_HEADER_SIZE,
              ours.size() - IGTL_HEADER_SIZE);
  ASSERT_TRUE(library->Unpack(1) & ::igtl::MessageHeader::UNPACK_BODY)
      << "libopenigtlink refused the body (CRC or size)";

  EXPECT_STREQ(library->GetDeviceType(), "IMAGE");
  EXPECT_STREQ(library->GetDeviceName(), "CamA");
  unsigned int seconds = 0, fraction = 0;
  library->GetTimeStamp(&seconds, &fraction);
  EXPECT_EQ(seconds, kSeconds);
  EXPECT_EQ(fraction, kFraction);
  int size[3];
  library->GetDimensions(size);
  EXPECT_EQ(size[0], 320);
  EXPECT_EQ(size[1], 240);
  EXPECT_EQ(size[2], 1);
  int subvolume[3], offset[3];
  library->GetSubVolume(subvolume, offset);
  EXPECT_EQ(subvolume[0], 320);
  EXPECT_EQ(subvolume[1], 240);
  EXPECT_EQ(offset[0], 0);
  EXPECT_EQ(library->GetScalarType(), ::igtl::ImageMessage::TYPE_UINT8);
  EXPECT_EQ(library->GetNumComponents(), 1);
  EXPECT_EQ(library->GetCoordinateSystem(), ::igtl::ImageMessage::COORDINATE_LPS);
  float spacing[3], origin[3];
  library->GetSpacing(spacing);
  library->GetOrigin(origin);
  EXPECT_FLOAT_EQ(spacing[0], 1.0f);
  EXPECT_FLOAT_EQ(spacing[1], 1.0f);
  EXPECT_FLOAT_EQ(origin[0], 0.0f);
  const auto* pixels = static_cast<const std::uint8_t*>(library->GetScalarPointer());
  EXPECT_EQ(Bytes(pixels, pixels + image.pixels.size()), image.pixels);
}

TEST(ImageMessage, LibraryBytesDecodeAndReencodeIdentically) {
  const GreyImage image = RandomImage(101, 37, 4);  // odd sizes: no padding anywhere
  const Bytes library = Packed(LibraryImage(image, "CamA"));
  const Message decoded = Decode(library);
  EXPECT_EQ(decoded.timestamp, kTimestamp);
  const GreyImage back = ReadImageMessage(decoded);
  EXPECT_EQ(back.width, 101);
  EXPECT_EQ(back.height, 37);
  EXPECT_EQ(back.pixels, image.pixels);
  EXPECT_EQ(Encode(MakeImageMessage("CamA", back, kTimestamp)), library);
}

TEST(ImageMessage, LittleEndianAndRasFromTheLibraryAreRead) {
  const GreyImage image = RandomImage(8, 8, 5);
  auto library = LibraryImage(image, "CamA");
  library->SetEndian(::igtl::ImageMessage::ENDIAN_LITTLE);
  library->SetCoordinateSystem(::igtl::ImageMessage::COORDINATE_RAS);
  EXPECT_EQ(ReadImageMessage(Decode(Packed(library))).pixels, image.pixels);
}

// The reason the reader gives for the library's image, or "" if it reads it.
std::string ReadProblem(::igtl::ImageMessage* library) {
  try {
    ReadImageMessage(Decode(Packed(library)));
    return "";
  } catch (const ProtocolError& e) {
    return e.what();
  }
}

TEST(ImageMessage, OtherScalarTypesAreRefusedWithTheReason) {
  auto library = ::igtl::ImageMessage::New();
  library->SetDeviceName("Depth");
  library->SetDimensions(4, 4, 1);
  library->SetScalarType(::igtl::ImageMessage::TYPE_UINT16);
  library->AllocateScalars();
  std::memset(library->GetScalarPointer(), 0, 32);
  const std::string problem = ReadProblem(library);
  EXPECT_THAT(problem, HasSubstr("IMAGE 'Depth'"));
  EXPECT_THAT(problem, HasSubstr("scalar type 5 (uint16)"));
}

TEST(ImageMessage, ColourImagesAreRefusedWithTheReason) {
  auto library = ::igtl::ImageMessage::New();
  library->SetDeviceName("Colour");
  library->SetDimensions(4, 4, 1);
  library->SetScalarType(::igtl::ImageMessage::TYPE_UINT8);
  library->SetNumComponents(3);
  library->AllocateScalars();
  std::memset(library->GetScalarPointer(), 0, 48);
  EXPECT_THAT(ReadProblem(library), HasSubstr("3 components per pixel"));
}

TEST(ImageMessage, VolumesAndSubVolumesAreRefusedWithTheReason) {
  auto volume = ::igtl::ImageMessage::New();
  volume->SetDimensions(4, 4, 2);
  volume->SetScalarType(::igtl::ImageMessage::TYPE_UINT8);
  volume->AllocateScalars();
  std::memset(volume->GetScalarPointer(), 0, 32);
  EXPECT_THAT(ReadProblem(volume), HasSubstr("one slice"));

  auto part = ::igtl::ImageMessage::New();
  part->SetDimensions(8, 8, 1);
  part->SetSubVolume(4, 4, 1, 2, 2, 0);
  part->SetScalarType(::igtl::ImageMessage::TYPE_UINT8);
  part->AllocateScalars();
  std::memset(part->GetScalarPointer(), 0, 16);
  EXPECT_THAT(ReadProblem(part), HasSubstr("not the whole image"));
}

TEST(ImageMessage, ContentShorterOrLongerThanTheSizeIsRefused) {
  Message message = MakeImageMessage("CamA", RandomImage(10, 10, 6), kTimestamp);
  message.content.pop_back();
  try {
    ReadImageMessage(message);
    FAIL() << "a short image was read";
  } catch (const ProtocolError& e) {
    EXPECT_THAT(e.what(), HasSubstr("99 pixel bytes for a 10x10 uint8 image (100 expected)"));
  }
  message.content.resize(kImageHeaderSize + 101);
  EXPECT_THROW(ReadImageMessage(message), ProtocolError);
  message.content.resize(30);  // not even the image header
  try {
    ReadImageMessage(message);
    FAIL() << "a cut image header was read";
  } catch (const ProtocolError& e) {
    EXPECT_THAT(e.what(), HasSubstr("IMAGE 'CamA'"));
  }
}

TEST(ImageMessage, AnotherTypeIsRefused) {
  Message message = MakeImageMessage("CamA", RandomImage(2, 2, 7));
  message.type = "TRANSFORM";
  EXPECT_THROW(ReadImageMessage(message), ProtocolError);
}

TEST(ImageMessage, MakingABadImageIsRefusedWithTheReason) {
  GreyImage wrong_length = RandomImage(10, 10, 8);
  wrong_length.pixels.pop_back();
  try {
    MakeImageMessage("CamA", wrong_length);
    FAIL() << "a wrong pixel count was encoded";
  } catch (const ProtocolError& e) {
    EXPECT_THAT(e.what(), HasSubstr("99 pixel bytes for a 10x10 image (100 expected)"));
  }
  EXPECT_THROW(MakeImageMessage("CamA", GreyImage{}), ProtocolError);
  GreyImage too_wide;
  too_wide.width = 70000;
  too_wide.height = 1;
  too_wide.pixels.resize(70000);
  EXPECT_THROW(MakeImageMessage("CamA", too_wide), ProtocolError);
}

}  // namespace
}  // namespace ostnav::igtl
