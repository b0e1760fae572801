// The command-line option parser of tools/ (tools/cli/options.h): what it accepts, what it
// refuses and how it says so.
#include "tools/cli/options.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace ostnav::cli {
namespace {

OptionSet Declared() {
  OptionSet options;
  options.Required("--out", "DIR", "folder for the report")
      .Value("--views", "N", "number of views")
      .Value("--noise-mm", "S", "noise")
      .Repeated("--layout", "FILE", "a tag layout")
      .OptionalValue("--tcp", "HOST:PORT", "listen on TCP")
      .Flag("--json", "print JSON")
      .Positionals("IN [OUT]", 1, 2);
  return options;
}

// The message of the UsageError that parsing `args` throws ("" if none).
std::string Refusal(const std::vector<std::string>& args) {
  try {
    Declared().Parse(args);
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(CliOptions, ReadsValuesFlagsAndPositionalsInEitherForm) {
  const ParsedOptions p =
      Declared().Parse({"in.mha", "--out", "r", "--views=12", "--layout", "a.json",
                        "--layout=b.json", "--json", "--noise-mm", "-0.25", "out.mha"});
  EXPECT_FALSE(p.help());
  EXPECT_EQ(p.Required("--out"), "r");
  EXPECT_EQ(p.Integer("--views", 0, 1, 200), 12);
  EXPECT_DOUBLE_EQ(p.Number("--noise-mm", 1), -0.25);  // a value may start with '-'
  EXPECT_EQ(p.All("--layout"), (std::vector<std::string>{"a.json", "b.json"}));
  EXPECT_TRUE(p.Flag("--json"));
  EXPECT_FALSE(p.Has("--tcp"));
  EXPECT_EQ(p.positionals(), (std::vector<std::string>{"in.mha", "out.mha"}));
}

TEST(CliOptions, FallbacksApplyOnlyWhenAnOptionIsAbsent) {
  const ParsedOptions p = Declared().Parse({"in", "--out", "r"});
  EXPECT_EQ(p.Integer("--views", 7, 1, 200), 7);
  EXPECT_DOUBLE_EQ(p.Number("--noise-mm", 0.5), 0.5);
  EXPECT_EQ(p.Get("--views", "none"), "none");
  EXPECT_FALSE(p.Get("--views").has_value());
  EXPECT_TRUE(p.All("--layout").empty());
  EXPECT_FALSE(p.Flag("--json"));
}

TEST(CliOptions, AnOptionalValueTakesTheNextWordOnlyWhenItIsNotAnOption) {
  EXPECT_EQ(Declared().Parse({"in", "--out", "r", "--tcp"}).Get("--tcp"), "");
  EXPECT_EQ(Declared().Parse({"in", "--out", "r", "--tcp", "--json"}).Get("--tcp"), "");
  EXPECT_EQ(Declared().Parse({"--tcp", "127.0.0.1:8765", "--out", "r", "in"}).Get("--tcp"),
            "127.0.0.1:8765");
}

TEST(CliOptions, NumbersAreRefusedNamingTheOptionAndTheText) {
  const ParsedOptions p =
      Declared().Parse({"in", "--out", "r", "--views", "abc", "--noise-mm", "1e999"});
  try {
    p.Integer("--views", 0, 10, 200);
    FAIL() << "no error";
  } catch (const UsageError& e) {
    EXPECT_EQ(std::string(e.what()), "--views: expected an integer from 10 to 200, got 'abc'");
  }
  try {
    p.Number("--noise-mm", 0);
    FAIL() << "no error";
  } catch (const UsageError& e) {
    EXPECT_EQ(std::string(e.what()), "--noise-mm: expected a number, got '1e999'");
  }
  EXPECT_THROW(Declared().Parse({"in", "--out", "r", "--views", "5"}).Integer("--views", 10, 200),
               UsageError);  // out of range
  EXPECT_THROW(Declared().Parse({"in", "--out", "r", "--views", "12.5"}).Integer("--views", 1, 99),
               UsageError);  // not whole
  EXPECT_THROW(ParseNumber("--tip", "nan"), UsageError);
  EXPECT_THROW(ParseNumber("--tip", ""), UsageError);
  EXPECT_THROW(ParseNumber("--tip", "3mm"), UsageError);
}

TEST(CliOptions, AWrongCommandLineIsRefusedWithTheReason) {
  EXPECT_EQ(Refusal({"in", "--out", "r", "--frobnicate"}), "unknown option '--frobnicate'");
  EXPECT_EQ(Refusal({"in", "--out", "r", "-x"}), "unknown option '-x'");
  EXPECT_EQ(Refusal({"in"}), "--out DIR is required");
  EXPECT_EQ(Refusal({"in", "--out"}), "--out needs a value (--out DIR)");
  EXPECT_EQ(Refusal({"in", "--out", "--json"}), "--out needs a value (--out DIR)");
  EXPECT_EQ(Refusal({"in", "--out", "a", "--out", "b"}), "--out is given twice");
  EXPECT_EQ(Refusal({"in", "--out", "r", "--json", "--json"}), "--json is given twice");
  EXPECT_EQ(Refusal({"in", "--out", "r", "--json=yes"}), "--json takes no value");
  EXPECT_EQ(Refusal({"--out", "r"}), "expected IN [OUT], got 0 argument(s)");
  EXPECT_EQ(Refusal({"a", "b", "c", "--out", "r"}), "unexpected argument 'c' (expected IN [OUT])");
  EXPECT_EQ(Refusal({"in", "--out", "r"}), "");
}

TEST(CliOptions, ValuesAndPositionalsMayStartWithASingleDash) {
  OptionSet options;
  options.Value("--tip", "X,Y,Z", "tip offset").Positionals("X,Y,Z...", 0, 3);
  const ParsedOptions p = options.Parse({"-3,4,5", "--tip", "-.5,1,2", "-"});
  EXPECT_EQ(p.Get("--tip"), "-.5,1,2");
  EXPECT_EQ(p.positionals(), (std::vector<std::string>{"-3,4,5", "-"}));
  // An option word is never a value, in either form.
  EXPECT_EQ(Refusal({"in", "--out=--json"}), "--out needs a value (--out DIR)");
}

TEST(CliOptions, TheFirstWrongWordIsReportedBeforeWhatIsMissing) {
  EXPECT_EQ(Refusal({"in", "--ot", "r"}), "unknown option '--ot'");  // not "--out is required"
  EXPECT_EQ(Refusal({"--frobnicate=3"}), "unknown option '--frobnicate'");
  EXPECT_EQ(Refusal({"a", "b", "c", "--frobnicate"}),
            "unexpected argument 'c' (expected IN [OUT])");
  EXPECT_EQ(Refusal({"in", "--views", "1", "--views=2"}), "--views is given twice");
}

TEST(CliOptions, HelpIsRecordedAnywhereAndNothingElseIsChecked) {
  EXPECT_TRUE(Declared().Parse({"--frobnicate", "-h"}).help());
  EXPECT_TRUE(Declared().Parse({"--help"}).help());
  const std::string help = Declared().Help();
  EXPECT_NE(help.find("  --out DIR"), std::string::npos) << help;
  EXPECT_NE(help.find("folder for the report (required)"), std::string::npos) << help;
  EXPECT_NE(help.find("--tcp [HOST:PORT]"), std::string::npos) << help;
  EXPECT_NE(help.find("a tag layout (repeatable)"), std::string::npos) << help;
  EXPECT_NE(help.find("  --json"), std::string::npos) << help;
}

TEST(CliOptions, ReadingAnUndeclaredNameIsAProgrammingError) {
  const ParsedOptions p = Declared().Parse({"in", "--out", "r"});
  EXPECT_THROW(p.Flag("--jsn"), std::logic_error);
  EXPECT_THROW(OptionSet().Flag("--a", "").Flag("--a", ""), std::logic_error);
}

TEST(CliOptions, ListsAreSplitAndCounted) {
  EXPECT_EQ(ParseNumbers("--tip", "12.5,-4,-158", 3), (std::vector<double>{12.5, -4, -158}));
  try {
    ParseNumbers("--tip", "1,2", 3);
    FAIL() << "no error";
  } catch (const UsageError& e) {
    EXPECT_EQ(std::string(e.what()), "--tip: expected 3 comma-separated numbers, got '1,2'");
  }
  EXPECT_THROW(ParseNumbers("--distortion", "0.1,,0.2"), UsageError);
  EXPECT_EQ(ParseInteger("--seed", "4000000000", 0, 4000000000LL), 4000000000LL);
}

}  // namespace
}  // namespace ostnav::cli
