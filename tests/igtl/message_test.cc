// Header and whole-message framing: the byte layout written out by hand, v3 extended header and
// metadata, and clear errors for everything that does not add up.
#include "igtl/message.h"

#include "igtl/crc64.h"
#include "igtl/metadata.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace ostnav::igtl {
namespace {

using Bytes = std::vector<std::uint8_t>;

std::uint64_t BigEndian(const Bytes& b, std::size_t at, int size) {
  std::uint64_t v = 0;
  for (int i = 0; i < size; ++i) v = (v << 8) | b[at + static_cast<std::size_t>(i)];
  return v;
}

template <class F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const ProtocolError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Header, ByteLayoutIsBigEndianWithZeroPaddedNames) {
  Message message = MakeMessage("STRING", "Console", 0x0011223344556677ULL);
  message.content = {0, 3, 0, 2, 'h', 'i'};
  const Bytes bytes = Encode(message);
  ASSERT_EQ(bytes.size(), 58u + 6u);
  EXPECT_EQ(BigEndian(bytes, 0, 2), 1u);
  EXPECT_EQ(std::string(bytes.begin() + 2, bytes.begin() + 14),
            std::string("STRING\0\0\0\0\0\0", 12));
  EXPECT_EQ(std::string(bytes.begin() + 14, bytes.begin() + 34),
            std::string("Console") + std::string(13, '\0'));
  EXPECT_EQ(BigEndian(bytes, 34, 8), 0x0011223344556677ULL);
  EXPECT_EQ(BigEndian(bytes, 42, 8), 6u);
  EXPECT_EQ(BigEndian(bytes, 50, 8), Crc64(std::span(bytes).subspan(58)));
  EXPECT_EQ(Decode(bytes), message);
}

TEST(Header, NamesThatDoNotFitAreRefusedNotCut) {
  EXPECT_NE(ErrorOf([] {
              Encode(MakeMessage("TRANSFORM", std::string(21, 'a')));
            }).find("longer than 20 bytes"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { Encode(MakeMessage("THIRTEEN_CHAR", "x")); }).find("longer than 12"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { Encode(MakeMessage("", "x")); }).find("type is empty"), std::string::npos);
  EXPECT_NO_THROW(Encode(MakeMessage("TWELVE_CHARS", std::string(20, 'a'))));
}

TEST(Header, VersionOtherThanOneOrTwoIsNotAHeader) {
  Bytes bytes = Encode(MakeMessage("GET_STATUS", "x"));
  bytes[1] = 3;
  EXPECT_NE(ErrorOf([&] { Decode(bytes); }).find("header version 3 is not 1 or 2"),
            std::string::npos);
}

TEST(Header, ControlCharactersInTheTypeAreNotAHeader) {
  Bytes bytes = Encode(MakeMessage("GET_STATUS", "x"));
  bytes[3] = '\n';
  EXPECT_NE(ErrorOf([&] { Decode(bytes); }).find("not printable ASCII"), std::string::npos);
}

TEST(Message, VersionTwoLayoutIsExtendedHeaderContentMetadataHeaderMetadata) {
  Message message = MakeMessage("TRANSFORM", "Tool", 1, kHeaderVersion2);
  message.content.assign(48, 0xEE);
  message.message_id = 0xCAFEBABE;
  message.metadata.Set("TransformStatus", "OK");
  message.metadata.Set("TransformValid", "true");
  const Bytes bytes = Encode(message);
  // 12 + 48 + (2 + 2 * 8) + (15 + 2 + 14 + 4)
  const std::size_t body = 12 + 48 + 18 + 35;
  ASSERT_EQ(bytes.size(), 58 + body);
  EXPECT_EQ(BigEndian(bytes, 0, 2), 2u);
  EXPECT_EQ(BigEndian(bytes, 42, 8), body);
  EXPECT_EQ(BigEndian(bytes, 58, 2), 12u);          // EXT_HEADER_SIZE
  EXPECT_EQ(BigEndian(bytes, 60, 2), 18u);          // METADATA_HEADER_SIZE
  EXPECT_EQ(BigEndian(bytes, 62, 4), 35u);          // METADATA_SIZE
  EXPECT_EQ(BigEndian(bytes, 66, 4), 0xCAFEBABEu);  // MESSAGE_ID
  EXPECT_EQ(bytes[70], 0xEE);
  EXPECT_EQ(bytes[117], 0xEE);
  const std::size_t meta = 58 + 12 + 48;
  EXPECT_EQ(BigEndian(bytes, meta, 2), 2u);       // COUNT
  EXPECT_EQ(BigEndian(bytes, meta + 2, 2), 15u);  // KEY_SIZE
  EXPECT_EQ(BigEndian(bytes, meta + 4, 2), 3u);   // VALUE_ENCODING US-ASCII
  EXPECT_EQ(BigEndian(bytes, meta + 6, 4), 2u);   // VALUE_SIZE
  EXPECT_EQ(BigEndian(bytes, meta + 10, 2), 14u);
  EXPECT_EQ(BigEndian(bytes, meta + 14, 4), 4u);
  EXPECT_EQ(std::string(bytes.begin() + static_cast<std::ptrdiff_t>(meta + 18), bytes.end()),
            "TransformStatusOKTransformValidtrue");
  EXPECT_EQ(BigEndian(bytes, 50, 8), Crc64(std::span(bytes).subspan(58)));
  EXPECT_EQ(Decode(bytes), message);
}

TEST(Message, VersionTwoWithoutMetadataStillHasTheCount) {
  const Bytes bytes = Encode(MakeMessage("GET_STATUS", "x", 0, kHeaderVersion2));
  ASSERT_EQ(bytes.size(), 58u + 12u + 2u);
  EXPECT_EQ(BigEndian(bytes, 60, 2), 2u);
  EXPECT_EQ(BigEndian(bytes, 70, 2), 0u);
}

TEST(Message, VersionTwoWithAnEmptyMetadataHeaderIsAccepted) {
  // Some senders leave the metadata header out entirely when there is none.
  Bytes body = {0, 12, 0, 0, 0, 0, 0, 0, 0, 0, 0, 5, 'a', 'b'};
  Header header{kHeaderVersion2, "CUSTOM", "x", 0, body.size(), Crc64(body)};
  Bytes bytes;
  AppendHeader(header, bytes);
  bytes.insert(bytes.end(), body.begin(), body.end());
  const Message message = Decode(bytes);
  EXPECT_EQ(message.message_id, 5u);
  EXPECT_EQ(message.content, (Bytes{'a', 'b'}));
  EXPECT_TRUE(message.metadata.empty());
}

TEST(Message, LargerExtendedHeaderOfALaterRevisionIsSkipped) {
  // EXT_HEADER_SIZE 16: four bytes of a future field, then the content and a count of 0.
  Bytes body = {0, 16, 0, 2, 0, 0, 0, 0, 0, 0, 0, 8, 9, 9, 9, 9, 'x', 'y', 0, 0};
  Header header{kHeaderVersion2, "CUSTOM", "x", 0, body.size(), Crc64(body)};
  Bytes bytes;
  AppendHeader(header, bytes);
  bytes.insert(bytes.end(), body.begin(), body.end());
  const Message message = Decode(bytes);
  EXPECT_EQ(message.message_id, 8u);
  EXPECT_EQ(message.content, (Bytes{'x', 'y'}));
  EXPECT_TRUE(message.metadata.empty());
}

TEST(Message, VersionOneCannotCarryMetadataOrAMessageId) {
  Message message = MakeMessage("TRANSFORM", "Tool");
  message.metadata.Set("TransformStatus", "OK");
  EXPECT_NE(ErrorOf([&] { Encode(message); }).find("need header version 2"), std::string::npos);
  message.metadata = {};
  message.message_id = 1;
  EXPECT_THROW(Encode(message), ProtocolError);
}

TEST(Message, TruncatedAndOverlongBytesAreRefused) {
  const Bytes bytes = Encode(MakeMessage("GET_STATUS", "x", 0, kHeaderVersion2));
  EXPECT_NE(ErrorOf([&] {
              Decode(std::span(bytes).first(30));
            }).find("DEVICE_NAME needs 20 bytes at offset 14, only 16 left"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              Decode(std::span(bytes).first(bytes.size() - 1));
            }).find("BODY_SIZE 14 but 13 bytes follow"),
            std::string::npos);
  Bytes longer = bytes;
  longer.push_back(0);
  EXPECT_THROW(Decode(longer), ProtocolError);
}

TEST(Message, CorruptedBodyIsACrcMismatch) {
  Bytes bytes = Encode(MakeMessage("GET_STATUS", "Polaris", 0, kHeaderVersion2));
  bytes.back() ^= 1;
  try {
    Decode(bytes);
    FAIL() << "no error";
  } catch (const CrcMismatch& e) {
    EXPECT_NE(std::string(e.what()).find("GET_STATUS 'Polaris'"), std::string::npos);
  }
}

Bytes WithBody(Bytes body) {
  Header header{kHeaderVersion2, "CUSTOM", "x", 0, body.size(), Crc64(body)};
  Bytes bytes;
  AppendHeader(header, bytes);
  bytes.insert(bytes.end(), body.begin(), body.end());
  return bytes;
}

TEST(Message, ExtendedHeaderThatDoesNotAddUpIsRefused) {
  // Body shorter than the extended header.
  EXPECT_NE(ErrorOf([] { Decode(WithBody({0, 12, 0})); }).find("needs 2 bytes"), std::string::npos);
  // EXT_HEADER_SIZE below 12.
  EXPECT_NE(ErrorOf([] {
              Decode(WithBody({0, 8, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}));
            }).find("does not fit"),
            std::string::npos);
  // One entry of key 1 + value 2 bytes, but METADATA_SIZE says 2.
  EXPECT_NE(ErrorOf([] {
              Decode(WithBody({0,   12, 0, 10, 0, 0, 0, 2, 0, 0, 0, 0,  // extended header
                               0,   1,  0, 1,  0, 3, 0, 0, 0, 2,        // count 1, key 1, value 2
                               'k', 'v'}));
            }).find("add up to 3 bytes but the extended header says 2"),
            std::string::npos);
  // Metadata header size inconsistent with its count.
  EXPECT_NE(ErrorOf([] {
              Decode(WithBody({0, 12, 0, 4, 0, 0, 0, 0, 0, 0, 0, 0,  // extended header
                               0, 1, 0, 0}));
            }).find("does not hold 1 entries"),
            std::string::npos);
}

TEST(Metadata, KeysAreUniqueAndKeepTheirOrder) {
  Metadata metadata;
  metadata.Set("b", "1");
  metadata.Set("a", "2");
  metadata.Set("b", "3");
  ASSERT_EQ(metadata.size(), 2u);
  EXPECT_EQ(metadata.entries()[0], (MetadataEntry{"b", "3", kEncodingUsAscii}));
  EXPECT_EQ(metadata.entries()[1].key, "a");
  ASSERT_NE(metadata.Find("a"), nullptr);
  EXPECT_EQ(metadata.Find("a")->value, "2");
  EXPECT_EQ(metadata.Find("c"), nullptr);
}

TEST(Metadata, ValuesMustBeValidInTheirEncoding) {
  Metadata metadata;
  EXPECT_NO_THROW(metadata.Set("name",
                               "Stra\xC3\x9F"
                               "e",
                               kEncodingUtf8));
  EXPECT_NE(ErrorOf([&] {
              metadata.Set("name",
                           "Stra\xC3\x9F"
                           "e",
                           kEncodingUsAscii);
            }).find("byte 4 is not US-ASCII"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { metadata.Set("name", "\xC3", kEncodingUtf8); }).find("cut off"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              metadata.Set("name", "\xC0\xAF", kEncodingUtf8);
            }).find("not a valid code point"),
            std::string::npos);  // overlong '/'
  EXPECT_NE(ErrorOf([&] {
              metadata.Set("name", "\xED\xA0\x80", kEncodingUtf8);
            }).find("not a valid code point"),
            std::string::npos);  // surrogate
  EXPECT_NE(ErrorOf([&] { metadata.Set("", "x"); }).find("key is empty"), std::string::npos);
  // Other encodings are carried as opaque bytes.
  EXPECT_NO_THROW(metadata.Set("latin1", "\xDF", 4));
}

TEST(Metadata, RepeatedKeyOnTheWireIsRefused) {
  Bytes body = {0, 12, 0, 18, 0, 0, 0, 4, 0,   0,   0,   0,  // extended header
                0, 2,                                        // two entries
                0, 1,  0, 3,  0, 0, 0, 1,                    // key 1, value 1
                0, 1,  0, 3,  0, 0, 0, 1, 'k', 'a', 'k', 'b'};
  EXPECT_NE(ErrorOf([&] { Decode(WithBody(body)); }).find("metadata key 'k' is repeated"),
            std::string::npos);
  body.back() = 'b';
  body[body.size() - 2] = 'j';  // keys k and j: fine
  EXPECT_EQ(Decode(WithBody(body)).metadata.size(), 2u);
}

}  // namespace
}  // namespace ostnav::igtl
