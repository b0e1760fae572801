// PHRQ, PHSR, PHINF, APIREV and VER replies (shared/ref/ndi-combined-api.md §2.3).
#include "ndi/port_handle_replies.h"

#include "core/refused_input.h"
#include "ndi/reply.h"
#include "ndi/version_replies.h"

#include <gtest/gtest.h>

namespace ostnav::ndi {
namespace {

TEST(Phrq, GuideExample) {
  EXPECT_EQ(DecodePhrqReply("04D715\r").value(), 0x04);
  EXPECT_EQ(EncodePhrqReply(0x04), "04D715\r");
  EXPECT_EQ(DecodePhrqReply(FormatAsciiReply("045")).error().kind, DecodeError::Kind::kMalformed);
  EXPECT_EQ(DecodePhrqReply(FormatAsciiReply("ERROR2D")).error().device_code, 0x2D);
}

TEST(Phsr, GuideExamples) {
  const Result<std::vector<PhsrEntry>> none = DecodePhsrReply("001414\r");
  ASSERT_TRUE(none);
  EXPECT_TRUE(none->empty());
  EXPECT_EQ(EncodePhsrReply({}), "001414\r");

  const Result<std::vector<PhsrEntry>> one = DecodePhsrReply("0101031F1AF\r");
  ASSERT_TRUE(one) << one.error().message;
  ASSERT_EQ(one->size(), 1u);
  EXPECT_EQ((*one)[0].handle, 0x01);
  EXPECT_EQ((*one)[0].status.bits, 0x031u);
  EXPECT_EQ(EncodePhsrReply(one.value()), "0101031F1AF\r");
}

TEST(Phsr, SeveralHandlesAndLyingCounts) {
  const std::vector<PhsrEntry> entries = {{0x0A, {0x001}}, {0x0B, {0x031}}, {0x0C, {0x0B1}}};
  const std::string frame = EncodePhsrReply(entries);
  EXPECT_EQ(frame.substr(0, 17), "030A0010B0310C0B1");
  EXPECT_EQ(DecodePhsrReply(frame).value(), entries);
  EXPECT_EQ(DecodePhsrReply(FormatAsciiReply("020A001")).error().kind,
            DecodeError::Kind::kMalformed);
  EXPECT_EQ(DecodePhsrReply(FormatAsciiReply("010A0010B031")).error().kind,
            DecodeError::Kind::kMalformed);
  EXPECT_EQ(DecodePhsrReply("0101031F1AE\r").error().kind, DecodeError::Kind::kBadCrc);
}

// The identity of 8700339 as its .rom gives it (main type 01, serial 0x34801403).
PhinfReply ReferenceIdentity() {
  PhinfReply reply;
  PhinfToolInfo info;
  info.main_type = 0x01;
  info.subtype = 0x00;
  info.manufacturer = "NDI";
  info.revision = "000";
  info.serial_number = 0x34801403;
  info.port_status.bits = 0x31;
  reply.tool_info = info;
  reply.part_number = "8700339";
  reply.marker_type = 0x29;
  reply.location =
      "P6-00123"
      "0"
      "1"
      "00"
      "00";
  return reply;
}

TEST(Phinf, ToolInfoFieldsAtTheirFixedWidths) {
  const std::string frame = EncodePhinfReply(ReferenceIdentity(), 0x0001);
  // 33 characters: type (8), manufacturer (12), revision (3), serial (8), port status (2).
  EXPECT_EQ(frame.substr(0, 33), "01000000NDI         0003480140331");
  const Result<PhinfReply> decoded = DecodePhinfReply(frame, 0x0001);
  ASSERT_TRUE(decoded) << decoded.error().message;
  EXPECT_EQ(decoded->tool_info->main_type, 0x01);
  EXPECT_EQ(TrimTrailing(decoded->tool_info->manufacturer), "NDI");
  EXPECT_EQ(decoded->tool_info->serial_number, 0x34801403u);
  EXPECT_TRUE(decoded->tool_info->port_status.enabled());
  EXPECT_FALSE(decoded->part_number);
}

TEST(Phinf, CombinedOptionsComeInIncreasingOrder) {
  // 0x0035 = 0001 | 0004 | 0010 | 0020, as PLUS (0025) and sawNDITracker (0021) combine them.
  const PhinfReply identity = ReferenceIdentity();
  const std::string frame = EncodePhinfReply(identity, 0x0035);
  EXPECT_EQ(frame.size(), 33u + 20 + 2 + 14 + 5);
  EXPECT_EQ(frame.substr(33, 20), "8700339             ");
  EXPECT_EQ(frame.substr(53, 2), "29");
  const Result<PhinfReply> decoded = DecodePhinfReply(frame, 0x0035);
  ASSERT_TRUE(decoded) << decoded.error().message;
  EXPECT_EQ(TrimTrailing(*decoded->part_number), "8700339");
  EXPECT_EQ(*decoded->marker_type, 0x29);
  EXPECT_EQ(*decoded->location, "P6-00123010000");
  // Decoding with the wrong option is an error, not a shifted identity.
  EXPECT_FALSE(DecodePhinfReply(frame, 0x0021));
  EXPECT_FALSE(DecodePhinfReply(frame, 0x0001));
}

TEST(Phinf, UnoccupiedAndMissingFields) {
  PhinfReply unoccupied;
  unoccupied.unoccupied = true;
  const Result<PhinfReply> decoded = DecodePhinfReply(EncodePhinfReply(unoccupied, 1), 1);
  ASSERT_TRUE(decoded);
  EXPECT_TRUE(decoded->unoccupied);
  EXPECT_THROW(EncodePhinfReply(PhinfReply{}, 0x0004), RefusedInput);
  EXPECT_EQ(DecodePhinfReply("OKAYA896\r", 1).error().kind, DecodeError::Kind::kMalformed);
  EXPECT_EQ(DecodePhinfReply(FormatAsciiReply("01"), 0x0100).error().kind,
            DecodeError::Kind::kUnsupported);
}

TEST(ApiRev, GuideExample) {
  const Result<ApiRevision> revision = DecodeApiRevReply("G.001.004A0C0\r");
  ASSERT_TRUE(revision) << revision.error().message;
  EXPECT_EQ(revision->family, 'G');
  EXPECT_EQ(revision->major, 1);
  EXPECT_EQ(revision->minor, 4);
  EXPECT_EQ(EncodeApiRevReply({'G', 1, 4}), "G.001.004A0C0\r");
  EXPECT_FALSE(DecodeApiRevReply(FormatAsciiReply("G.01.004")));
  EXPECT_THROW(EncodeApiRevReply({'G', 1000, 0}), RefusedInput);
}

TEST(Ver, GuideExampleLinesAndFreezeTag) {
  const std::vector<std::string> lines = {"Polaris Spectra Control Firmware",
                                          "NDI S/N: P7-00733",
                                          "Characterization Date: 06/04/08",
                                          "Freeze Tag: Polaris Spectra Rev 006.001",
                                          "Freeze Date: 03/26/08",
                                          "(C) Northern Digital Inc."};
  const std::string frame = EncodeVerReply(lines);
  EXPECT_EQ(frame.substr(0, 33), "Polaris Spectra Control Firmware\n");
  const Result<VersionInfo> info = DecodeVerReply(frame);
  ASSERT_TRUE(info) << info.error().message;
  EXPECT_EQ(info->lines, lines);
  EXPECT_EQ(info->freeze_tag, " Polaris Spectra Rev 006.001");
  // VER 5: "012".
  const Result<VersionInfo> ver5 = DecodeVerReply("0124A94\r");
  ASSERT_TRUE(ver5);
  EXPECT_EQ(ver5->lines, std::vector<std::string>{"012"});
}

}  // namespace
}  // namespace ostnav::ndi
