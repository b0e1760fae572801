#pragma once
// Logging with levels to stderr and, optionally, a file (spdlog underneath, kept out of headers).
//
//   OSTNAV_LOG_INFO("tracker " << name << " back after " << seconds << " s");
//
// Messages are built only when their level is enabled. Thread-safe.

#include <functional>
#include <sstream>
#include <string>
#include <string_view>

namespace ostnav {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarning = 2, kError = 3, kOff = 4 };

void SetLogLevel(LogLevel level);
LogLevel GetLogLevel();
bool LogEnabled(LogLevel level);
// "debug", "info", "warning", "error", "off"; throws std::invalid_argument on anything else.
LogLevel LogLevelFromString(std::string_view name);

// Also write every message to `path` (appending). Throws std::runtime_error if it cannot be opened.
void LogToFile(const std::string& path);

void Log(LogLevel level, std::string_view message);

// While alive, every message is also passed to `observer` (tests use this to see warnings).
class ScopedLogObserver {
 public:
  using Observer = std::function<void(LogLevel, std::string_view)>;
  explicit ScopedLogObserver(Observer observer);
  ~ScopedLogObserver();
  ScopedLogObserver(const ScopedLogObserver&) = delete;
  ScopedLogObserver& operator=(const ScopedLogObserver&) = delete;

 private:
  int id_;
};

}  // namespace ostnav

#define OSTNAV_LOG_AT(level, expr)                    \
  do {                                                \
    if (::ostnav::LogEnabled(level)) {                \
      std::ostringstream ostnav_log_stream_;          \
      ostnav_log_stream_ << expr;                     \
      ::ostnav::Log(level, ostnav_log_stream_.str()); \
    }                                                 \
  } while (false)
#define OSTNAV_LOG_DEBUG(expr) OSTNAV_LOG_AT(::ostnav::LogLevel::kDebug, expr)
#define OSTNAV_LOG_INFO(expr) OSTNAV_LOG_AT(::ostnav::LogLevel::kInfo, expr)
#define OSTNAV_LOG_WARNING(expr) OSTNAV_LOG_AT(::ostnav::LogLevel::kWarning, expr)
#define OSTNAV_LOG_ERROR(expr) OSTNAV_LOG_AT(::ostnav::LogLevel::kError, expr)
