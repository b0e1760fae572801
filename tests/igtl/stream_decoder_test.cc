// The incremental stream decoder: the same messages whatever the chunking; corrupted, lying and
// garbage input gives error values, never a crash, an over-read or an allocation from a size.
#include "igtl/stream_decoder.h"

#include "igtl/crc64.h"
#include "igtl/status_message.h"
#include "igtl/string_message.h"
#include "igtl/transform_message.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace ostnav::igtl {
namespace {

using Bytes = std::vector<std::uint8_t>;

// A mixed stream: v1 and v2 headers, metadata, an empty body, an unknown type.
std::vector<Message> SampleMessages() {
  std::vector<Message> messages;
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
  pose.topRightCorner<3, 1>() = Eigen::Vector3d(1.5, -2.25, 300);
  messages.push_back(MakeTransformMessage("StylusToTracker", pose, 0x0102030405060708ULL));
  Message v3 = MakeTransformMessage("StylusTipToReference", pose, 77, kHeaderVersion2);
  v3.metadata.Set("TransformStatus", "OK");
  v3.metadata.Set("Comment",
                  "gr\xC3\xBC\xC3\x9F"
                  "e",
                  kEncodingUtf8);
  v3.message_id = 9;
  messages.push_back(v3);
  messages.push_back(MakeMessage("GET_STATUS", "Polaris"));
  messages.push_back(MakeStatusMessage("Polaris", {StatusCode::kBusy, 3, "Busy", "initialising"}));
  Message unknown = MakeMessage("OSTNAV_XYZ", "Future", 5, kHeaderVersion2);
  unknown.content = {1, 2, 3, 4, 5, 6, 7};
  messages.push_back(unknown);
  messages.push_back(MakeMessage("EMPTY_V3", "", 0, kHeaderVersion2));
  messages.push_back(MakeStringMessage("Console", {kEncodingUsAscii, std::string(3000, 'a')}));
  return messages;
}

Bytes EncodeAll(const std::vector<Message>& messages) {
  Bytes stream;
  for (const Message& m : messages) AppendEncoded(m, stream);
  return stream;
}

// Feeds the stream in chunks of the sizes `next_chunk` gives and collects every item.
template <class ChunkSize>
std::vector<StreamItem> FeedInChunks(const Bytes& stream, ChunkSize next_chunk) {
  StreamDecoder decoder;
  std::vector<StreamItem> items;
  std::size_t at = 0;
  while (at < stream.size()) {
    const std::size_t n = std::min(next_chunk(), stream.size() - at);
    decoder.Feed(std::span(stream).subspan(at, n));
    at += n;
    while (auto item = decoder.Next()) items.push_back(std::move(*item));
  }
  EXPECT_EQ(decoder.buffered(), 0u);
  return items;
}

std::vector<Message> MessagesOf(const std::vector<StreamItem>& items) {
  std::vector<Message> messages;
  for (const StreamItem& item : items) {
    if (const Message* m = std::get_if<Message>(&item)) {
      messages.push_back(*m);
    } else {
      ADD_FAILURE() << "unexpected error: " << std::get<StreamError>(item).message;
    }
  }
  return messages;
}

TEST(StreamDecoder, AllAtOnceOneByteAtATimeAndRandomChunksGiveTheSameMessages) {
  const std::vector<Message> messages = SampleMessages();
  const Bytes stream = EncodeAll(messages);
  EXPECT_EQ(MessagesOf(FeedInChunks(stream, [&] { return stream.size(); })), messages);
  EXPECT_EQ(MessagesOf(FeedInChunks(stream, [] { return std::size_t{1}; })), messages);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    std::uniform_int_distribution<std::size_t> size(1, 200);
    EXPECT_EQ(MessagesOf(FeedInChunks(stream, [&] { return size(rng); })), messages);
  }
}

TEST(StreamDecoder, UnknownTypesComeOutAsGenericMessages) {
  const std::vector<Message> messages = SampleMessages();
  const std::vector<Message> out =
      MessagesOf(FeedInChunks(EncodeAll(messages), [] { return std::size_t{13}; }));
  ASSERT_EQ(out.size(), messages.size());
  EXPECT_EQ(out[4].type, "OSTNAV_XYZ");
  EXPECT_EQ(out[4].content, (std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6, 7}));
}

TEST(StreamDecoder, WaitsForTheWholeMessage) {
  const Bytes bytes = Encode(SampleMessages()[1]);
  StreamDecoder decoder;
  decoder.Feed(std::span(bytes).first(bytes.size() - 1));
  EXPECT_FALSE(decoder.Next().has_value());
  EXPECT_EQ(decoder.buffered(), bytes.size() - 1);
  decoder.Feed(std::span(bytes).last(1));
  const auto item = decoder.Next();
  ASSERT_TRUE(item.has_value());
  EXPECT_EQ(std::get<Message>(*item), SampleMessages()[1]);
  EXPECT_FALSE(decoder.Next().has_value());
}

TEST(StreamDecoder, BadCrcIsAnErrorAndTheNextMessageStillComesOut) {
  const std::vector<Message> messages = SampleMessages();
  Bytes stream = Encode(messages[0]);
  const std::size_t second_start = stream.size();
  AppendEncoded(messages[1], stream);
  AppendEncoded(messages[2], stream);
  stream[second_start + kHeaderSize + 20] ^= 0x01;  // one bit in the second body

  const std::vector<StreamItem> items = FeedInChunks(stream, [] { return std::size_t{7}; });
  ASSERT_EQ(items.size(), 3u);
  EXPECT_EQ(std::get<Message>(items[0]), messages[0]);
  const StreamError& error = std::get<StreamError>(items[1]);
  EXPECT_EQ(error.kind, StreamError::Kind::kBadCrc);
  EXPECT_FALSE(error.fatal);
  EXPECT_EQ(error.stream_offset, second_start);
  EXPECT_NE(error.message.find("StylusTipToReference"), std::string::npos) << error.message;
  EXPECT_EQ(std::get<Message>(items[2]), messages[2]);
}

TEST(StreamDecoder, AbsurdBodySizeIsFatalBeforeAnyBodyByteIsAwaited) {
  Header header;
  header.type = "IMAGE";
  header.device_name = "Liar";
  header.body_size = 1ULL << 40;  // 1 TiB
  Bytes bytes;
  AppendHeader(header, bytes);
  StreamDecoder decoder;
  decoder.Feed(bytes);
  const auto item = decoder.Next();
  ASSERT_TRUE(item.has_value());
  const StreamError& error = std::get<StreamError>(*item);
  EXPECT_EQ(error.kind, StreamError::Kind::kBodyTooLarge);
  EXPECT_TRUE(error.fatal);
  EXPECT_TRUE(decoder.failed());
  EXPECT_NE(error.message.find("1099511627776"), std::string::npos) << error.message;
  // Sticky: the stream cannot be followed any more, later bytes are ignored.
  decoder.Feed(Encode(SampleMessages()[0]));
  EXPECT_EQ(decoder.buffered(), 0u);
  EXPECT_EQ(std::get<StreamError>(*decoder.Next()).kind, StreamError::Kind::kBodyTooLarge);
}

TEST(StreamDecoder, LimitIsConfigurable) {
  const Bytes bytes = Encode(SampleMessages()[6]);  // 3004-byte STRING body
  StreamDecoder strict(3003);
  strict.Feed(bytes);
  EXPECT_EQ(std::get<StreamError>(*strict.Next()).kind, StreamError::Kind::kBodyTooLarge);
  StreamDecoder exact(3004);
  exact.Feed(bytes);
  EXPECT_TRUE(std::holds_alternative<Message>(*exact.Next()));
}

TEST(StreamDecoder, ALargeClaimedBodyUnderTheLimitGrowsMemoryOnlyWithReceivedBytes) {
  Header header;
  header.type = "IMAGE";
  header.body_size = 15 * 1024 * 1024;
  Bytes bytes;
  AppendHeader(header, bytes);
  bytes.resize(bytes.size() + 100, 0xAB);
  StreamDecoder decoder;
  decoder.Feed(bytes);
  EXPECT_FALSE(decoder.Next().has_value());
  EXPECT_EQ(decoder.buffered(), kHeaderSize + 100);
}

TEST(StreamDecoder, GarbageIsFatal) {
  const Bytes garbage = {'G',  'E',  'T',  ' ', '/', ' ', 'H', 'T', 'T', 'P', '/',  '1',  '.',
                         '1',  '\r', '\n', 'H', 'o', 's', 't', ':', ' ', 'x', '\r', '\n', '\r',
                         '\n', 0,    0,    0,   0,   0,   0,   0,   0,   0,   0,    0,    0,
                         0,    0,    0,    0,   0,   0,   0,   0,   0,   0,   0,    0,    0,
                         0,    0,    0,    0,   0,   0,   0,   0,   0};
  StreamDecoder decoder;
  decoder.Feed(garbage);
  const StreamError error = std::get<StreamError>(*decoder.Next());
  EXPECT_EQ(error.kind, StreamError::Kind::kNotAHeader);
  EXPECT_TRUE(error.fatal);
  EXPECT_NE(error.message.find("header version"), std::string::npos) << error.message;
}

TEST(StreamDecoder, InconsistentExtendedHeaderIsSkippedWithAnError) {
  // A v3 message whose METADATA_SIZE claims more than the body holds, with a correct CRC.
  const std::vector<Message> messages = SampleMessages();
  Bytes stream = Encode(messages[1]);
  const std::size_t body_size = stream.size() - kHeaderSize;
  stream[kHeaderSize + 4] = 0x7F;  // METADATA_SIZE high byte
  const std::uint64_t crc = Crc64(std::span(stream).subspan(kHeaderSize));
  for (int i = 0; i < 8; ++i) stream[50 + i] = static_cast<std::uint8_t>(crc >> (56 - 8 * i));
  AppendEncoded(messages[0], stream);

  const std::vector<StreamItem> items = FeedInChunks(stream, [] { return std::size_t{64}; });
  ASSERT_EQ(items.size(), 2u);
  const StreamError& error = std::get<StreamError>(items[0]);
  EXPECT_EQ(error.kind, StreamError::Kind::kBadFraming);
  EXPECT_FALSE(error.fatal);
  EXPECT_NE(error.message.find("does not fit a body of " + std::to_string(body_size)),
            std::string::npos)
      << error.message;
  EXPECT_EQ(std::get<Message>(items[1]), messages[0]);
}

TEST(StreamDecoder, RandomCorruptionNeverCrashesAndEveryItemIsAMessageOrAnError) {
  // Mutated streams: each item is either a message that re-encodes to a valid message or an
  // error; the decoder never reads outside its buffer (run under -DOSTNAV_SANITIZE=address).
  const Bytes clean = EncodeAll(SampleMessages());
  std::mt19937 rng(11);
  int messages = 0, errors = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    Bytes stream = clean;
    std::uniform_int_distribution<std::size_t> position(0, stream.size() - 1);
    const int flips = 1 + trial % 4;
    for (int k = 0; k < flips; ++k) stream[position(rng)] = static_cast<std::uint8_t>(rng());
    if (trial % 3 == 0) stream.resize(position(rng));  // truncated as well
    StreamDecoder decoder(1 << 20);
    std::uniform_int_distribution<std::size_t> chunk(1, 300);
    std::size_t at = 0;
    while (at < stream.size()) {
      const std::size_t n = std::min(chunk(rng), stream.size() - at);
      decoder.Feed(std::span(stream).subspan(at, n));
      at += n;
      while (auto item = decoder.Next()) {
        if (const Message* m = std::get_if<Message>(&*item)) {
          ++messages;
          EXPECT_NO_THROW(Decode(Encode(*m)));
        } else {
          ++errors;
          EXPECT_FALSE(std::get<StreamError>(*item).message.empty());
          if (std::get<StreamError>(*item).fatal) break;
        }
      }
      if (decoder.failed()) break;
    }
  }
  EXPECT_GT(messages, 0);
  EXPECT_GT(errors, 0);
}

}  // namespace
}  // namespace ostnav::igtl
