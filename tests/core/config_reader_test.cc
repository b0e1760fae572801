// The configuration reader: typed getters, field paths in errors, unknown-key detection with
// suggestions, syntax errors with line and column.
#include "core/config_reader.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

namespace ostnav {
namespace {

namespace fs = std::filesystem;

// Runs `read` and returns the ConfigError it throws; records a test failure if it throws nothing.
template <typename Read>
ConfigError CaughtError(Read read) {
  try {
    read();
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no ConfigError was thrown";
  return ConfigError("", "", "");
}

// A fresh folder per test, removed afterwards.
class ConfigReaderFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    static std::atomic<int> counter{0};
    folder_ = fs::temp_directory_path() / ("ostnav_config_reader_test_" + std::to_string(getpid()) +
                                           "_" + std::to_string(counter++));
    fs::create_directories(folder_);
  }
  void TearDown() override { fs::remove_all(folder_); }

  fs::path Write(const std::string& name, const std::string& text) {
    const fs::path path = folder_ / name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }

  fs::path folder_;
};

const fs::path kFile = "setup.json";

TEST(ConfigReader, ReadsEveryType) {
  const ConfigNode root = ParseConfigText(R"({
    "name": "Polaris", "port": 8765, "scale": 0.5, "whole": 2, "on": true,
    "names": ["a", "b"], "numbers": [1, 2, 3], "values": [1.5, 2],
    "tcp": {"host": "127.0.0.1"}, "items": [{"x": 1}, {"x": 2}]
  })",
                                          kFile);
  EXPECT_EQ(root.Required<std::string>("name"), "Polaris");
  EXPECT_EQ(root.Required<int>("port"), 8765);
  EXPECT_EQ(root.Required<double>("scale"), 0.5);
  EXPECT_EQ(root.Required<double>("whole"), 2.0);  // an integer is also a number
  EXPECT_TRUE(root.Required<bool>("on"));
  EXPECT_EQ(root.Required<std::vector<std::string>>("names"), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(root.Required<std::vector<int>>("numbers"), (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(root.Required<std::vector<double>>("values"), (std::vector<double>{1.5, 2.0}));
  const ConfigNode tcp = root.Required<ConfigNode>("tcp");
  EXPECT_EQ(tcp.path(), "tcp");
  EXPECT_EQ(tcp.Required<std::string>("host"), "127.0.0.1");
  const auto items = root.Required<std::vector<ConfigNode>>("items");
  ASSERT_EQ(items.size(), 2u);
  EXPECT_EQ(items[1].path(), "items[1]");
  EXPECT_EQ(items[1].Required<int>("x"), 2);
  EXPECT_NO_THROW(tcp.RejectUnknownKeys());
  EXPECT_NO_THROW(root.RejectUnknownKeys());
}

TEST(ConfigReader, OptionalGivesTheDefaultOnlyWhenAbsent) {
  const ConfigNode root = ParseConfigText(R"({"port": 9000})", kFile);
  EXPECT_EQ(root.Optional<int>("port", 18944), 9000);
  EXPECT_EQ(root.Optional<int>("timeout", 5), 5);
  EXPECT_EQ(root.Optional<std::string>("host", "localhost"), "localhost");
  EXPECT_EQ(root.Find<int>("port"), 9000);
  EXPECT_EQ(root.Find<int>("volume"), std::nullopt);
  EXPECT_TRUE(root.Has("port"));
  EXPECT_FALSE(root.Has("missing"));
}

TEST(ConfigReader, WrongTypeSaysWhatWasExpectedAndFound) {
  const ConfigNode root = ParseConfigText(
      R"({"port": "8765", "rate": 60.5, "on": 1, "name": 7, "list": {}, "tcp": [], "x": null})",
      kFile);
  const ConfigError error = CaughtError([&] { root.Required<int>("port"); });
  EXPECT_EQ(error.file(), "setup.json");
  EXPECT_EQ(error.field_path(), "port");
  EXPECT_EQ(error.reason(), "expected an integer, found the string \"8765\"");
  EXPECT_STREQ(error.what(), "setup.json: port: expected an integer, found the string \"8765\"");
  EXPECT_EQ(error.line(), 0u);

  EXPECT_EQ(CaughtError([&] { root.Required<int>("rate"); }).reason(),
            "expected an integer, found the number 60.5");
  EXPECT_EQ(CaughtError([&] { root.Required<bool>("on"); }).reason(),
            "expected true or false, found the number 1");
  EXPECT_EQ(CaughtError([&] { root.Required<std::string>("name"); }).reason(),
            "expected a string, found the number 7");
  EXPECT_EQ(CaughtError([&] { root.Required<std::vector<int>>("list"); }).reason(),
            "expected an array [ ... ], found an object");
  EXPECT_EQ(CaughtError([&] { root.Required<ConfigNode>("tcp"); }).reason(),
            "expected an object { ... }, found an array");
  EXPECT_EQ(CaughtError([&] { root.Required<double>("x"); }).reason(),
            "expected a number, found null");
}

TEST(ConfigReader, IntegerThatDoesNotFitIsRefused) {
  const ConfigNode root = ParseConfigText(R"({"big": 3000000000, "small": -3000000000})", kFile);
  EXPECT_EQ(CaughtError([&] { root.Required<int>("big"); }).reason(),
            "the integer 3000000000 is too large");
  EXPECT_EQ(CaughtError([&] { root.Required<int>("small"); }).reason(),
            "the integer -3000000000 is too large");
}

TEST(ConfigReader, ErrorsNameTheNestedFieldPath) {
  const ConfigNode root =
      ParseConfigText(R"({"devices": [{"tcp": {"port": 1}}, {"tcp": {"port": 70000}}]})", kFile);
  const auto devices = root.Required<std::vector<ConfigNode>>("devices");
  const ConfigNode tcp = devices[1].Required<ConfigNode>("tcp");
  const ConfigError error = CaughtError([&] { tcp.Required<int>("port", InRange(1, 65535)); });
  EXPECT_EQ(error.field_path(), "devices[1].tcp.port");
  EXPECT_EQ(error.reason(), "70000 is out of range: expected 1 to 65535");
  EXPECT_STREQ(error.what(),
               "setup.json: devices[1].tcp.port: 70000 is out of range: expected 1 to 65535");

  // Elements of a list of values have their index in the path too.
  const ConfigNode lists = ParseConfigText(R"({"numbers": [1, 2, "three"]})", kFile);
  const ConfigError element_error =
      CaughtError([&] { lists.Required<std::vector<int>>("numbers"); });
  EXPECT_EQ(element_error.field_path(), "numbers[2]");
  EXPECT_EQ(element_error.reason(), "expected an integer, found the string \"three\"");
}

TEST(ConfigReader, ChecksRefuseWithTheirReason) {
  const ConfigNode root = ParseConfigText(
      R"({"transport": "usb", "baud": 12345, "gain": -1.5, "name": "", "level": 0.25})", kFile);
  EXPECT_EQ(CaughtError([&] {
              root.Required<std::string>("transport", OneOf({"serial", "tcp"}));
            }).reason(),
            "\"usb\" is not allowed: expected \"serial\" or \"tcp\"");
  EXPECT_EQ(CaughtError([&] {
              root.Required<int>("baud", OneOf({9600, 19200, 115200}));
            }).reason(),
            "12345 is not allowed: expected 9600, 19200 or 115200");
  EXPECT_EQ(CaughtError([&] { root.Required<double>("gain", Positive()); }).reason(),
            "-1.5 is not allowed: expected a number greater than 0");
  EXPECT_EQ(CaughtError([&] { root.Required<std::string>("name", NotEmpty()); }).reason(),
            "must not be empty");
  EXPECT_EQ(CaughtError([&] { root.Required<double>("level", InRange(0.5, 1.0)); }).reason(),
            "0.25 is out of range: expected 0.5 to 1.0");
  EXPECT_EQ(CaughtError([&] { root.Required<int>("baud", AtLeast(20000)); }).reason(),
            "12345 is out of range: expected at least 20000");
  // A value that passes is returned unchanged.
  EXPECT_EQ(root.Required<double>("level", InRange(0.0, 1.0)), 0.25);
}

TEST(ConfigReader, MissingRequiredField) {
  const ConfigNode root = ParseConfigText(R"({"tcp": {"host": "a"}})", kFile);
  const ConfigNode tcp = root.Required<ConfigNode>("tcp");
  // "host" is two edits from "port": too far to be taken for a misspelling.
  const ConfigError error = CaughtError([&] { tcp.Required<int>("port"); });
  EXPECT_EQ(error.field_path(), "tcp.port");
  EXPECT_EQ(error.reason(), "required field is missing");
}

TEST(ConfigReader, MissingRequiredFieldPointsAtALikelyMisspelling) {
  const ConfigNode root = ParseConfigText(R"({"prot": 8765})", kFile);
  const ConfigError error = CaughtError([&] { root.Required<int>("port"); });
  EXPECT_EQ(error.field_path(), "port");
  EXPECT_EQ(error.reason(), "required field is missing (the object has 'prot': a misspelling?)");
}

TEST(ConfigReader, UnknownKeySuggestsTheClosestKnownKey) {
  const ConfigNode root = ParseConfigText(R"({"host": "a", "prot": 8765})", kFile);
  EXPECT_EQ(root.Required<std::string>("host"), "a");
  EXPECT_EQ(root.Optional<int>("port", 8765), 8765);
  const ConfigError error = CaughtError([&] { root.RejectUnknownKeys(); });
  EXPECT_EQ(error.field_path(), "prot");
  EXPECT_EQ(error.reason(), "unknown key; did you mean 'port'?");
  EXPECT_STREQ(error.what(), "setup.json: prot: unknown key; did you mean 'port'?");
}

TEST(ConfigReader, UnknownKeySuggestionIsTheClosestWithinTwoEdits) {
  const ConfigNode two_edits = ParseConfigText(R"({"prots": 1})", kFile);
  two_edits.Optional<int>("port", 0);
  EXPECT_EQ(CaughtError([&] { two_edits.RejectUnknownKeys(); }).reason(),
            "unknown key; did you mean 'port'?");

  const ConfigNode closest = ParseConfigText(R"({"bad": 1})", kFile);
  for (const char* key : {"port", "band", "baud"}) closest.Has(key);
  // "band" and "baud" are both one edit away (ties go to the first in alphabetical order).
  EXPECT_EQ(CaughtError([&] { closest.RejectUnknownKeys(); }).reason(),
            "unknown key; did you mean 'band'?");
}

TEST(ConfigReader, UnknownKeyFarFromEveryKnownKeyHasNoSuggestion) {
  const ConfigNode root = ParseConfigText(R"({"host": "a", "colour": "red"})", kFile);
  root.Required<std::string>("host");
  const ConfigError error = CaughtError([&] { root.RejectUnknownKeys(); });
  EXPECT_EQ(error.field_path(), "colour");
  EXPECT_EQ(error.reason(), "unknown key");
}

TEST(ConfigReader, UnknownKeyInANestedObjectNamesItsPath) {
  const ConfigNode root = ParseConfigText(R"({"devices": [{"name": "a", "baudd": 9600}]})", kFile);
  const ConfigNode device = root.Required<std::vector<ConfigNode>>("devices")[0];
  device.Required<std::string>("name");
  device.Optional<int>("baud", 115200);
  const ConfigError error = CaughtError([&] { device.RejectUnknownKeys(); });
  EXPECT_EQ(error.field_path(), "devices[0].baudd");
  EXPECT_EQ(error.reason(), "unknown key; did you mean 'baud'?");
}

TEST(ConfigReader, SyntaxErrorGivesLineAndColumn) {
  // Line 3 is `  "b": tru`; the parser stops on the newline after "tru", column 11.
  const ConfigError error =
      CaughtError([&] { ParseConfigText("{\n  \"a\": 1,\n  \"b\": tru\n}\n", kFile); });
  EXPECT_EQ(error.line(), 3u);
  EXPECT_EQ(error.column(), 11u);
  EXPECT_EQ(error.field_path(), "");
  EXPECT_NE(error.reason().find("invalid literal"), std::string::npos) << error.reason();
  EXPECT_EQ(std::string(error.what()).rfind("setup.json:3:11: syntax error", 0), 0u)
      << error.what();
}

TEST(ConfigReader, TrailingCommaIsASyntaxErrorAtTheBrace) {
  const ConfigError error = CaughtError([&] { ParseConfigText(R"({"a": 1,})", kFile); });
  EXPECT_EQ(error.line(), 1u);
  EXPECT_EQ(error.column(), 9u);  // the '}'
  EXPECT_NE(error.reason().find("expected string literal"), std::string::npos) << error.reason();
}

TEST(ConfigReader, UnclosedObjectIsASyntaxErrorAtTheEnd) {
  const ConfigError error = CaughtError([&] { ParseConfigText("{\n\"a\": 1\n", kFile); });
  EXPECT_EQ(error.line(), 3u);
  EXPECT_EQ(error.column(), 1u);
  EXPECT_NE(error.reason().find("unexpected end of input"), std::string::npos) << error.reason();
}

TEST(ConfigReader, EmptyFileIsRefused) {
  for (const std::string text : {"", "  \n\t\n"}) {
    const ConfigError error = CaughtError([&] { ParseConfigText(text, kFile); });
    EXPECT_EQ(error.reason(), "the file is empty; expected a JSON object { ... }");
    EXPECT_STREQ(error.what(), "setup.json: the file is empty; expected a JSON object { ... }");
  }
}

TEST(ConfigReader, TopLevelMustBeAnObject) {
  EXPECT_EQ(CaughtError([&] { ParseConfigText(R"([{"name": "a"}])", kFile); }).reason(),
            "the top level must be a JSON object { ... }, found an array");
  EXPECT_EQ(CaughtError([&] { ParseConfigText("42", kFile); }).reason(),
            "the top level must be a JSON object { ... }, found the number 42");
}

TEST(ConfigReader, DuplicateKeyIsRefusedWithItsPath) {
  const ConfigError top = CaughtError([&] { ParseConfigText(R"({"a": 1, "a": 2})", kFile); });
  EXPECT_EQ(top.field_path(), "a");
  EXPECT_EQ(top.reason(), "this key appears twice in the same object; keep only one");

  const ConfigError nested = CaughtError([&] {
    ParseConfigText(
        R"({"x": [1, [2, 3]], "devices": [{"name": "a"}, {"name": "b", "tcp": {"port": 1, "port": 2}}]})",
        kFile);
  });
  EXPECT_EQ(nested.field_path(), "devices[1].tcp.port");

  // The same key in different objects is fine.
  EXPECT_NO_THROW(ParseConfigText(R"({"a": {"name": 1}, "b": {"name": 2}, "name": 3})", kFile));
}

TEST(ConfigReader, RelativePathsResolveAgainstTheFilesFolder) {
  const ConfigNode root = ParseConfigText("{}", "/opt/setups/or1/setup.json");
  EXPECT_EQ(root.folder(), fs::path("/opt/setups/or1"));
  EXPECT_EQ(root.ResolvePath("tools/stylus.rom"), fs::path("/opt/setups/or1/tools/stylus.rom"));
  EXPECT_EQ(root.ResolvePath("../shared/a.rom"), fs::path("/opt/setups/shared/a.rom"));
  EXPECT_EQ(root.ResolvePath("/data/a.rom"), fs::path("/data/a.rom"));
}

TEST_F(ConfigReaderFiles, LoadsAFile) {
  const fs::path path = Write("setup.json", R"({"port": 8765})");
  const ConfigNode root = LoadConfigFile(path);
  EXPECT_EQ(root.file(), path.string());
  EXPECT_EQ(root.folder(), folder_);
  EXPECT_EQ(root.Required<int>("port"), 8765);
}

TEST_F(ConfigReaderFiles, MissingFileIsRefused) {
  const fs::path path = folder_ / "nothing.json";
  const ConfigError error = CaughtError([&] { LoadConfigFile(path); });
  EXPECT_EQ(error.file(), path.string());
  EXPECT_EQ(error.reason(), "the file does not exist");
  EXPECT_EQ(CaughtError([&] { LoadConfigFile(folder_); }).reason(), "this is a folder, not a file");
}

TEST_F(ConfigReaderFiles, SyntaxErrorInAFileNamesTheFile) {
  const fs::path path = Write("bad.json", "{\n  \"port\": 8765\n  \"host\": \"a\"\n}\n");
  const ConfigError error = CaughtError([&] { LoadConfigFile(path); });
  EXPECT_EQ(error.file(), path.string());
  // The missing comma is noticed once the parser has read the string "host" (columns 3 to 8);
  // the position is the last character it read.
  EXPECT_EQ(error.line(), 3u);
  EXPECT_EQ(error.column(), 8u);
  EXPECT_EQ(std::string(error.what()).rfind(path.string() + ":3:8: ", 0), 0u) << error.what();
}

TEST(EditDistance, KnownValues) {
  EXPECT_EQ(EditDistance("", ""), 0u);
  EXPECT_EQ(EditDistance("port", "port"), 0u);
  EXPECT_EQ(EditDistance("", "abc"), 3u);
  EXPECT_EQ(EditDistance("abc", ""), 3u);
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3u);
  EXPECT_EQ(EditDistance("prot", "port"), 1u);  // a swap of neighbours is one edit
  EXPECT_EQ(EditDistance("ab", "ba"), 1u);
  EXPECT_EQ(EditDistance("host", "port"), 2u);
  EXPECT_EQ(EditDistance("ca", "abc"), 3u);  // optimal string alignment: no edits of a swap
  EXPECT_EQ(EditDistance("baudd", "baud"), 1u);
  EXPECT_EQ(EditDistance("flaw", "lawn"), 2u);
}

}  // namespace
}  // namespace ostnav
