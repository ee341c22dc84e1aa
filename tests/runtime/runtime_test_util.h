// Helpers of the runtime tests: temporary folders, hand-made logs and a Main() run in-process.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>
#include <lcm/lcm-cpp.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "civnav/runtime/program.h"

namespace civnav::runtime::testing {

namespace fs = std::filesystem;

inline fs::path TempDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("civnav_runtime_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

inline void WriteFile(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

inline std::string ReadFile(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline laser_spots_t Spots(int64_t utime, const std::string& source) {
  laser_spots_t m{};
  m.utime = utime;
  m.source = source;
  m.module = 0;
  m.n_spots = 1;
  m.spots.resize(1);
  m.spots[0].screen = laser_spot_t::SCREEN_B;
  m.n_distances = 0;
  return m;
}

inline std::vector<uint8_t> Encode(const laser_spots_t& m) {
  std::vector<uint8_t> b(m.getEncodedSize());
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

inline void Append(lcm::LogFile* log, const std::string& channel, std::vector<uint8_t> bytes,
                   int64_t timestamp) {
  lcm::LogEvent ev{};
  ev.timestamp = timestamp;
  ev.channel = channel;
  ev.datalen = static_cast<int32_t>(bytes.size());
  ev.data = bytes.data();
  ASSERT_EQ(log->writeEvent(&ev), 0);
}

/// Main() of `spec` with `args` after the program name.
inline int RunMain(const ProgramSpec& spec, const NodeFactory& factory,
                   const std::vector<std::string>& args) {
  std::vector<std::string> storage = args;
  storage.insert(storage.begin(), spec.name);
  std::vector<char*> argv;
  for (auto& s : storage) argv.push_back(s.data());
  return Main(static_cast<int>(argv.size()), argv.data(), spec, factory);
}

}  // namespace civnav::runtime::testing
