// Logging levels, observers and the log file.
#include "core/logging.h"

#include "core/atomic_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <vector>

namespace ostnav {
namespace {

TEST(Logging, LevelNames) {
  EXPECT_EQ(LogLevelFromString("debug"), LogLevel::kDebug);
  EXPECT_EQ(LogLevelFromString("warning"), LogLevel::kWarning);
  EXPECT_THROW(LogLevelFromString("verbose"), std::invalid_argument);
}

TEST(Logging, ObserverSeesMessagesAtEveryLevel) {
  const LogLevel saved = GetLogLevel();
  SetLogLevel(LogLevel::kError);
  std::vector<std::pair<LogLevel, std::string>> seen;
  {
    ScopedLogObserver observer(
        [&](LogLevel level, std::string_view message) { seen.emplace_back(level, message); });
    OSTNAV_LOG_WARNING("tool "
                       << "Stylus"
                       << " missing for " << 2 << " frames");
    OSTNAV_LOG_DEBUG("detail");
  }
  OSTNAV_LOG_WARNING("after the observer is gone");
  SetLogLevel(saved);
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0].first, LogLevel::kWarning);
  EXPECT_EQ(seen[0].second, "tool Stylus missing for 2 frames");
  EXPECT_EQ(seen[1].first, LogLevel::kDebug);
}

TEST(Logging, DisabledMessagesAreNotBuilt) {
  const LogLevel saved = GetLogLevel();
  SetLogLevel(LogLevel::kWarning);
  int evaluated = 0;
  auto count = [&] { return ++evaluated; };
  OSTNAV_LOG_DEBUG("value " << count());
  OSTNAV_LOG_ERROR("value " << count());
  SetLogLevel(saved);
  EXPECT_EQ(evaluated, 1);
}

TEST(Logging, WritesToAFile) {
  const auto path = std::filesystem::temp_directory_path() / "ostnav_logging_test.log";
  std::filesystem::remove(path);
  LogToFile(path.string());
  OSTNAV_LOG_ERROR("written to the file 12345");
  const std::string contents = ReadFile(path);
  EXPECT_NE(contents.find("written to the file 12345"), std::string::npos) << contents;
  EXPECT_NE(contents.find("[error]"), std::string::npos) << contents;
  // A folder cannot be made under a regular file, even as root.
  EXPECT_THROW(LogToFile((path.string() + "/below-a-file.log")), std::runtime_error);
}

}  // namespace
}  // namespace ostnav
