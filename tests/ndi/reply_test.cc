// ASCII reply framing: every reply example of shared/ref/ndi-combined-api.md byte for byte,
// OKAY/WARNING/ERROR classification, and corrupt or truncated frames rejected.
#include "ndi/reply.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace ostnav::ndi {
namespace {

std::span<const std::uint8_t> Bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

TEST(AsciiReply, PublishedExamplesFormatByteForByte) {
  // Reply text -> the frame the guide prints (⏎ = CR).
  const std::vector<std::pair<std::string, std::string>> examples = {
      {"OKAY", "OKAYA896\r"},
      {"RESET", "RESETBE6F\r"},
      {"SCUONLY", "SCUONLYC3E3\r"},
      {"G.001.004", "G.001.004A0C0\r"},
      {"1", "1D4C1\r"},
      {"00", "001414\r"},
      {"0101031", "0101031F1AF\r"},
      {"04", "04D715\r"},
      {"012", "0124A94\r"},
      {"3", "31540\r"},
      {"0000003F", "0000003FEEEC\r"},
      {"ERROR0C", "ERROR0C4E42\r"},
  };
  for (const auto& [text, frame] : examples) {
    EXPECT_EQ(FormatAsciiReply(text), frame);
    if (text.starts_with("ERROR")) continue;
    const Result<AsciiReply> reply = DecodeAsciiReply(frame);
    ASSERT_TRUE(reply) << frame << ": " << reply.error().message;
    EXPECT_EQ(reply->text, text);
  }
}

TEST(AsciiReply, OkayAndWarningsAreClassified) {
  EXPECT_EQ(DecodeAsciiReply("OKAYA896\r")->word, ReplyWord::kOkay);
  EXPECT_EQ(DecodeOkayReply("OKAYA896\r")->word, ReplyWord::kOkay);

  const Result<AsciiReply> bare = DecodeAsciiReply(FormatAsciiReply("WARNING"));
  ASSERT_TRUE(bare);
  EXPECT_EQ(bare->word, ReplyWord::kWarning);
  EXPECT_EQ(bare->warning_code, 0);

  const Result<AsciiReply> w05 = DecodeOkayReply(FormatAsciiReply("WARNING05"));
  ASSERT_TRUE(w05);
  EXPECT_EQ(w05->word, ReplyWord::kWarning);
  EXPECT_EQ(w05->warning_code, 5);
  EXPECT_EQ(DeviceWarningDescription(5), "the default marker wavelength was chosen");

  EXPECT_EQ(DecodeAsciiReply("04D715\r")->word, ReplyWord::kData);
  const Result<AsciiReply> data = DecodeOkayReply("04D715\r");
  ASSERT_FALSE(data);
  EXPECT_EQ(data.error().kind, DecodeError::Kind::kMalformed);
}

TEST(AsciiReply, ErrorRepliesMapToNamedDeviceErrors) {
  const Result<AsciiReply> reply = DecodeAsciiReply("ERROR0C4E42\r");
  ASSERT_FALSE(reply);
  EXPECT_EQ(reply.error().kind, DecodeError::Kind::kDeviceError);
  EXPECT_EQ(reply.error().device_code, static_cast<int>(DeviceError::kInvalidInCurrentMode));
  EXPECT_EQ(reply.error().message, "ERROR0C: command not valid in the current mode");

  const std::vector<std::pair<DeviceError, std::string>> named = {
      {DeviceError::kInvalidCommand, "invalid command"},
      {DeviceError::kBadCommandCrc, "CRC in command does not match"},
      {DeviceError::kInvalidPortHandle, "invalid port handle"},
      {DeviceError::kSromReadFault, "tool or SROM fault, unable to initialize"},
      {DeviceError::kAllHandlesAllocated, "all handles allocated"},
      {DeviceError::kToolDefinitionError, "tool definition file error (bad CRC or invalid format)"},
      {DeviceError::kDeviceNotPresent, "device not present"},
      {DeviceError::kSyncPortGpioFailed, "GPIO access on the sync port failed"},
  };
  for (const auto& [code, description] : named) {
    const Result<AsciiReply> result = DecodeOkayReply(FormatErrorReply(code));
    ASSERT_FALSE(result);
    EXPECT_EQ(result.error().kind, DecodeError::Kind::kDeviceError);
    EXPECT_EQ(result.error().device_code, static_cast<int>(code));
    EXPECT_EQ(DeviceErrorDescription(static_cast<int>(code)), description);
  }
  EXPECT_EQ(DeviceErrorWord(DeviceError::kToolDefinitionError), "ERROR40");
  EXPECT_EQ(DeviceErrorDescription(0x18), "reserved");
  EXPECT_EQ(DeviceErrorDescription(0x00), "unknown error code");
  EXPECT_EQ(DescribeDeviceError(0x2B), "ERROR2B: port handle not allocated");
}

TEST(AsciiReply, CorruptCrcIsRejected) {
  const Result<AsciiReply> flipped_text = DecodeAsciiReply("OKAZA896\r");
  ASSERT_FALSE(flipped_text);
  EXPECT_EQ(flipped_text.error().kind, DecodeError::Kind::kBadCrc);
  const Result<AsciiReply> flipped_crc = DecodeAsciiReply("OKAYA897\r");
  ASSERT_FALSE(flipped_crc);
  EXPECT_EQ(flipped_crc.error().kind, DecodeError::Kind::kBadCrc);
  // A corrupted ERROR reply is a bad CRC, not a device error.
  const Result<AsciiReply> bad_error = DecodeAsciiReply("ERROR0C4E43\r");
  ASSERT_FALSE(bad_error);
  EXPECT_EQ(bad_error.error().kind, DecodeError::Kind::kBadCrc);
  // Lower-case CRC digits are accepted (hex is hex); other characters are not.
  EXPECT_TRUE(DecodeAsciiReply("OKAYa896\r"));
  EXPECT_EQ(DecodeAsciiReply("OKAYA8G6\r").error().kind, DecodeError::Kind::kMalformed);
}

TEST(AsciiReply, TruncatedFramesAreRejected) {
  for (const std::string frame : {"", "OKAYA896", "OKAYA89", "A89\r", "\r"}) {
    const Result<AsciiReply> reply = DecodeAsciiReply(frame);
    ASSERT_FALSE(reply) << frame;
    EXPECT_EQ(reply.error().kind, DecodeError::Kind::kTruncated) << frame;
  }
  EXPECT_EQ(DecodeAsciiReply("OK\rAYA896\r").error().kind, DecodeError::Kind::kMalformed);
}

TEST(ReplyStream, FindsTheEndOfAsciiAndBinaryReplies) {
  EXPECT_EQ(CompleteReplyLength({}).value(), 0u);
  EXPECT_EQ(CompleteReplyLength(Bytes("OKAYA8")).value(), 0u);
  EXPECT_EQ(CompleteReplyLength(Bytes("OKAYA896\rRESETBE6F\r")).value(), 9u);
  // The BX example's header: body of 0x57 bytes, total 6 + 87 + 2.
  std::vector<std::uint8_t> bx = {0xC4, 0xA5, 0x57, 0x00, 0x13, 0x23};
  EXPECT_EQ(CompleteReplyLength(bx).value(), 0u);
  bx.resize(95, 0);
  EXPECT_EQ(CompleteReplyLength(bx).value(), 95u);
  bx.resize(100, 0);
  EXPECT_EQ(CompleteReplyLength(bx).value(), 95u);
  bx[4] ^= 1;  // a header that lies about its length fails its CRC
  EXPECT_EQ(CompleteReplyLength(bx).error().kind, DecodeError::Kind::kBadCrc);
}

}  // namespace
}  // namespace ostnav::ndi
