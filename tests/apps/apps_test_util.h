// Helpers of the whole-program tests: a temporary folder and a shell command with its output.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace civnav::apps_test {

namespace fs = std::filesystem;

/// A fresh folder under the temporary directory, removed at the end of its scope.
struct Dir {
  explicit Dir(const std::string& name)
      : path(fs::temp_directory_path() /
             ("civnav_apps_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Dir() { fs::remove_all(path); }
  std::string operator/(const std::string& f) const { return (path / f).string(); }
  fs::path path;
};

/// A shell snippet that waits (up to 30 s) until some process here has bound UDP `port`: a program
/// started in the background is listening once its LCM socket exists, however loaded the machine.
inline std::string WaitForUdpPort(int port) {
  return "for i in $(seq 300); do ss -uln | grep -q ':" + std::to_string(port) +
         " ' && break; sleep 0.1; done; sleep 0.2; ";
}

/// A shell snippet that asks the background job `$pid` to stop with SIGINT, repeating every 0.5 s
/// until it has gone (a signal that arrives before its handler exists is ignored in a
/// non-interactive shell's background job), then waits for it and keeps its exit status.
inline std::string StopWithSigint() {
  return "sleep 0.5; while kill -INT $pid 2> /dev/null; do sleep 0.5; done; wait $pid";
}

inline std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

/// Runs a shell command; returns its exit status (-1 if it did not exit) and stdout+stderr.
inline int RunCmd(const std::string& cmd, std::string* output = nullptr) {
  const std::string capture =
      (fs::temp_directory_path() / ("civnav_cmd_" + std::to_string(::getpid()))).string();
  const int rc = std::system((cmd + " > " + capture + " 2>&1").c_str());
  if (output) *output = ReadText(capture);
  fs::remove(capture);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace civnav::apps_test
