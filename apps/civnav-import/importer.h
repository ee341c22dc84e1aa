// What every civnav-import format shares: the output (an LCM log stamped with the messages' utimes,
// or any LCM URL), argument parsing, number parsing and the exit-status rule (2 for a usage or
// start-up error, 1 for a failure while importing). Each format lives in its own source file and
// is listed once in main.cpp's table; its file-format reader lives in a library.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace civnav::import {

/// A mistake in the command line or an input/output that cannot be opened: exit status 2.
class StartupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One format of civnav-import.
struct Importer {
  const char* name;
  /// Its usage, starting with "civnav-import NAME ...", and what it reads and writes.
  const char* usage;
  /// Runs it on the arguments after the format name; returns the exit status.
  int (*run)(const std::vector<std::string>& args);
};

/// Positional arguments and `--name VALUE` options, in the order given.
struct Args {
  std::vector<std::string> positional;
  std::map<std::string, std::string> options;

  bool Has(const std::string& name) const { return options.count(name) != 0; }
  std::string Get(const std::string& name, const std::string& fallback) const;
};

/// Splits `args` into positional arguments and the options named in `with_value` (each takes one
/// value). Throws StartupError for an unknown option, a repeated one or a missing value.
Args ParseArgs(const std::vector<std::string>& args, const std::vector<std::string>& with_value);

/// Strict number parsing: the whole text, finite, in range.
bool ParseInt(const std::string& s, long long* v);
bool ParseReal(const std::string& s, double* v);

/// Writes messages to a log file (a plain path or a file://PATH?mode=w|a URL), each event stamped
/// with its message's utime, or publishes them to any other LCM URL. Throws StartupError when the
/// target cannot be opened.
class Output {
 public:
  explicit Output(const std::string& target);

  template <class T>
  void Write(const std::string& channel, const T& msg) {
    if (lcm_) {
      lcm_->publish(channel, &msg);
      return;
    }
    buffer_.resize(static_cast<size_t>(msg.getEncodedSize()));
    msg.encode(buffer_.data(), 0, static_cast<int>(buffer_.size()));
    WriteEvent(channel, msg.utime);
  }

 private:
  void WriteEvent(const std::string& channel, int64_t utime);

  std::unique_ptr<lcm::LCM> lcm_;
  std::unique_ptr<lcm::LogFile> log_;
  std::vector<uint8_t> buffer_;
};

/// The importers, in the order --help lists them (main.cpp).
const std::vector<Importer>& Importers();

/// The formats (one file each).
int ImportSpots(const std::vector<std::string>& args);
int ImportCarmen(const std::vector<std::string>& args);
int ImportImages(const std::vector<std::string>& args);
int ImportPlaza(const std::vector<std::string>& args);
int ImportRawlog(const std::vector<std::string>& args);

}  // namespace civnav::import
