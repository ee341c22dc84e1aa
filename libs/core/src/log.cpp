#include "civnav/core/log.h"

#include <atomic>
#include <cstdio>
#include <mutex>
#include <stdexcept>

namespace civnav {
namespace {

std::atomic<int> g_level{static_cast<int>(LogLevel::kInfo)};

std::mutex& LogMutex() {
  static std::mutex mu;
  return mu;
}

}  // namespace

const char* LogLevelName(LogLevel level) {
  switch (level) {
    case LogLevel::kError:
      return "error";
    case LogLevel::kWarn:
      return "warn";
    case LogLevel::kInfo:
      return "info";
    case LogLevel::kDebug:
      return "debug";
  }
  return "unknown";
}

LogLevel ParseLogLevel(const std::string& name) {
  std::string l = name;
  for (char& c : l) {
    if (c >= 'A' && c <= 'Z') {
      c = static_cast<char>(c - 'A' + 'a');
    }
  }
  if (l == "error") {
    return LogLevel::kError;
  }
  if (l == "warn" || l == "warning") {
    return LogLevel::kWarn;
  }
  if (l == "info") {
    return LogLevel::kInfo;
  }
  if (l == "debug") {
    return LogLevel::kDebug;
  }
  throw std::invalid_argument("unknown log level \"" + name +
                              "\" (valid: error, warn, info, debug)");
}

void SetLogLevel(LogLevel level) { g_level.store(static_cast<int>(level)); }

LogLevel GetLogLevel() { return static_cast<LogLevel>(g_level.load()); }

bool LogEnabled(LogLevel level) { return static_cast<int>(level) <= g_level.load(); }

void Log(LogLevel level, const std::string& msg) {
  if (!LogEnabled(level)) {
    return;
  }
  std::string line = std::string("[") + LogLevelName(level) + "] " + msg + "\n";
  std::lock_guard<std::mutex> lock(LogMutex());
  std::fwrite(line.data(), 1, line.size(), stderr);
  std::fflush(stderr);
}

bool OnceLogger::Note(const std::string& kind, const std::string& message) {
  ++total_;
  const uint64_t n = ++counts_[kind];
  Log(n == 1 ? level_ : LogLevel::kDebug, message);
  return n == 1;
}

uint64_t OnceLogger::count(const std::string& kind) const {
  const auto it = counts_.find(kind);
  return it == counts_.end() ? 0 : it->second;
}

}  // namespace civnav
