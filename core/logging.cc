#include "core/logging.h"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <map>
#include <mutex>
#include <stdexcept>

namespace ostnav {
namespace {

struct LogState {
  std::shared_ptr<spdlog::logger> logger;
  std::atomic<int> level{static_cast<int>(LogLevel::kInfo)};
  std::mutex observers_mutex;
  std::map<int, ScopedLogObserver::Observer> observers;
  std::atomic<int> observer_count{0};  // read without the lock on every disabled message
  int next_observer_id = 0;

  LogState() {
    auto to_stderr = std::make_shared<spdlog::sinks::stderr_sink_mt>();
    logger = std::make_shared<spdlog::logger>("ostnav", to_stderr);
    logger->set_pattern("%Y-%m-%d %H:%M:%S.%e [%l] %v");
    logger->set_level(spdlog::level::trace);  // our own level check runs first
    logger->flush_on(spdlog::level::warn);
  }
};

LogState& State() {
  static LogState state;
  return state;
}

spdlog::level::level_enum ToSpdlog(LogLevel level) {
  switch (level) {
    case LogLevel::kDebug:
      return spdlog::level::debug;
    case LogLevel::kInfo:
      return spdlog::level::info;
    case LogLevel::kWarning:
      return spdlog::level::warn;
    case LogLevel::kError:
      return spdlog::level::err;
    case LogLevel::kOff:
      return spdlog::level::off;
  }
  return spdlog::level::info;
}

}  // namespace

void SetLogLevel(LogLevel level) {
  State().level = static_cast<int>(level);
}
LogLevel GetLogLevel() {
  return static_cast<LogLevel>(State().level.load());
}
bool LogEnabled(LogLevel level) {
  LogState& state = State();
  return static_cast<int>(level) >= state.level.load() || state.observer_count.load() > 0;
}

LogLevel LogLevelFromString(std::string_view name) {
  if (name == "debug") return LogLevel::kDebug;
  if (name == "info") return LogLevel::kInfo;
  if (name == "warning" || name == "warn") return LogLevel::kWarning;
  if (name == "error") return LogLevel::kError;
  if (name == "off") return LogLevel::kOff;
  throw std::invalid_argument("unknown log level '" + std::string(name) +
                              "' (expected debug, info, warning, error or off)");
}

void LogToFile(const std::string& path) {
  try {
    auto sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>(path, /*truncate=*/false);
    State().logger->sinks().push_back(sink);
  } catch (const spdlog::spdlog_ex& e) {
    throw std::runtime_error("cannot open log file " + path + ": " + e.what());
  }
}

void Log(LogLevel level, std::string_view message) {
  LogState& state = State();
  if (static_cast<int>(level) >= state.level.load() && level != LogLevel::kOff) {
    state.logger->log(ToSpdlog(level), "{}", message);
  }
  std::lock_guard lock(state.observers_mutex);
  for (auto& [id, observer] : state.observers) observer(level, message);
}

ScopedLogObserver::ScopedLogObserver(Observer observer) {
  LogState& state = State();
  std::lock_guard lock(state.observers_mutex);
  id_ = state.next_observer_id++;
  state.observers[id_] = std::move(observer);
  ++state.observer_count;
}

ScopedLogObserver::~ScopedLogObserver() {
  LogState& state = State();
  std::lock_guard lock(state.observers_mutex);
  state.observers.erase(id_);
  --state.observer_count;
}

}  // namespace ostnav
