// Diagnostics with levels, to stderr. The only place in civnav library code that writes anything;
// results go to files or LCM, never to stdout.
#pragma once

#include <cstdint>
#include <map>
#include <string>

namespace civnav {

/// Severity, most severe first: a message is written when its level is at or above (numerically
/// at most) the global level.
enum class LogLevel { kError = 0, kWarn = 1, kInfo = 2, kDebug = 3 };

/// "error", "warn", "info", "debug".
const char* LogLevelName(LogLevel level);
/// Parses a level name (case-insensitive; "warning" is accepted for "warn"). Throws
/// std::invalid_argument naming the valid names.
LogLevel ParseLogLevel(const std::string& name);

/// The global level; kInfo until set. Thread-safe.
void SetLogLevel(LogLevel level);
LogLevel GetLogLevel();
/// Whether a message of `level` would be written (to skip building expensive messages).
bool LogEnabled(LogLevel level);

/// Writes `[level] msg` and a newline to stderr in one piece, under a lock shared by all threads.
void Log(LogLevel level, const std::string& msg);
inline void LogError(const std::string& msg) { Log(LogLevel::kError, msg); }
inline void LogWarn(const std::string& msg) { Log(LogLevel::kWarn, msg); }
inline void LogInfo(const std::string& msg) { Log(LogLevel::kInfo, msg); }
inline void LogDebug(const std::string& msg) { Log(LogLevel::kDebug, msg); }

/// Logs the first occurrence of each kind of problem (e.g. "bad message") at its level and only
/// counts the rest (which are logged at debug level), so that a stream of bad input does not
/// flood stderr yet every occurrence is accounted for. Not thread-safe: use one per thread or
/// guard it.
class OnceLogger {
 public:
  explicit OnceLogger(LogLevel level = LogLevel::kWarn) : level_(level) {}

  /// Counts one occurrence of `kind`; logs `message` and returns true the first time.
  bool Note(const std::string& kind, const std::string& message);

  /// Occurrences by kind.
  const std::map<std::string, uint64_t>& counts() const { return counts_; }
  uint64_t count(const std::string& kind) const;
  uint64_t total() const { return total_; }

 private:
  LogLevel level_;
  std::map<std::string, uint64_t> counts_;
  uint64_t total_ = 0;
};

}  // namespace civnav
