// Command framing in the forms clients send (shared/ref/ndi-combined-api.md §1.1, §2.2).
#include "ndi/command.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace ostnav::ndi {
namespace {

TEST(FormatCommand, MatchesWhatNdicapiAndPlusSend) {
  EXPECT_EQ(FormatCommand("INIT"), "INIT:E3A5\r");
  EXPECT_EQ(FormatCommand("VER", "0"), "VER:065EE\r");
  EXPECT_EQ(FormatCommand("GETINFO", "Features.Firmware.Version"),
            "GETINFO:Features.Firmware.Version0492\r");
  EXPECT_EQ(FormatCommand("TX", "0801"), "TX:0801C19B\r");
}

TEST(FormatCommand, SpaceFormHasNoCrc) {
  EXPECT_EQ(FormatCommand("BX", "0801", CommandForm::kSpace), "BX 0801\r");
  EXPECT_EQ(FormatCommand("PHINF", "0A0021", CommandForm::kSpace), "PHINF 0A0021\r");
  EXPECT_EQ(FormatCommand("INIT", "", CommandForm::kSpace), "INIT \r");
}

TEST(FormatCommand, RefusesBadNamesAndEmbeddedCr) {
  EXPECT_THROW(FormatCommand(""), std::invalid_argument);
  EXPECT_THROW(FormatCommand("TX:"), std::invalid_argument);
  EXPECT_THROW(FormatCommand("TX", "08\r01"), std::invalid_argument);
}

TEST(ParseCommand, AcceptsAllThreeForms) {
  const Result<Command> crc = ParseCommand("TX:0801C19B\r");
  ASSERT_TRUE(crc) << crc.error().message;
  EXPECT_EQ(crc->name, "TX");
  EXPECT_EQ(crc->parameters, "0801");
  EXPECT_EQ(crc->form, CommandForm::kWithCrc);

  const Result<Command> init = ParseCommand("INIT:E3A5");
  ASSERT_TRUE(init);
  EXPECT_EQ(init->name, "INIT");
  EXPECT_EQ(init->parameters, "");

  const Result<Command> space = ParseCommand("phinf 0A0021\r");
  ASSERT_TRUE(space);
  EXPECT_EQ(space->name, "PHINF");
  EXPECT_EQ(space->parameters, "0A0021");
  EXPECT_EQ(space->form, CommandForm::kSpace);

  const Result<Command> init_space = ParseCommand("INIT \r");
  ASSERT_TRUE(init_space);
  EXPECT_EQ(init_space->form, CommandForm::kSpace);
  EXPECT_EQ(init_space->parameters, "");

  const Result<Command> bare = ParseCommand("INIT\r");
  ASSERT_TRUE(bare);
  EXPECT_EQ(bare->name, "INIT");
  EXPECT_EQ(bare->form, CommandForm::kBare);

  const Result<Command> phrq = ParseCommand(FormatCommand("PHRQ", "*********1****"));
  ASSERT_TRUE(phrq);
  EXPECT_EQ(phrq->parameters, "*********1****");
}

TEST(ParseCommand, KeepsParameterCaseAndLowerCaseCrcDigits) {
  const Result<Command> set =
      ParseCommand(FormatCommand("SET", "Param.Tracking.Selected Volume=1"));
  ASSERT_TRUE(set);
  EXPECT_EQ(set->parameters, "Param.Tracking.Selected Volume=1");
  EXPECT_TRUE(ParseCommand("TX:0801c19b\r"));
}

TEST(ParseCommand, RejectsBadCrcTruncationAndGarbage) {
  const Result<Command> bad = ParseCommand("TX:0801C19C\r");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().kind, DecodeError::Kind::kBadCrc);
  // A colon form without a CRC: "TX:0801" reads its last four characters as a CRC.
  EXPECT_EQ(ParseCommand("TX:0801\r").error().kind, DecodeError::Kind::kBadCrc);
  EXPECT_EQ(ParseCommand("INIT:\r").error().kind, DecodeError::Kind::kTruncated);
  EXPECT_EQ(ParseCommand("\r").error().kind, DecodeError::Kind::kMalformed);
  EXPECT_EQ(ParseCommand(" TX 0801").error().kind, DecodeError::Kind::kMalformed);
  EXPECT_EQ(ParseCommand("TX;0801").error().kind, DecodeError::Kind::kMalformed);
}

}  // namespace
}  // namespace ostnav::ndi
