// The events of an LCM log file, in file order, for program tests that compare or decode them.
#pragma once

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace civnav::apps_test {

struct Event {
  int64_t timestamp;
  std::string channel;
  std::vector<uint8_t> data;
};

inline std::vector<Event> ReadEvents(const std::string& path) {
  std::vector<Event> out;
  lcm::LogFile log(path, "r");
  EXPECT_TRUE(log.good()) << path;
  if (!log.good()) return out;
  for (const lcm::LogEvent* e = log.readNextEvent(); e; e = log.readNextEvent()) {
    const auto* p = static_cast<const uint8_t*>(e->data);
    out.push_back({e->timestamp, e->channel, std::vector<uint8_t>(p, p + e->datalen)});
  }
  return out;
}

/// Writes one message as an event stamped with its utime.
template <class T>
void WriteEvent(lcm::LogFile* log, const std::string& channel, const T& m) {
  std::vector<uint8_t> buf(static_cast<size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  lcm::LogEvent e{};
  e.timestamp = m.utime;
  e.channel = channel;
  e.datalen = static_cast<int32_t>(buf.size());
  e.data = buf.data();
  log->writeEvent(&e);
}

}  // namespace civnav::apps_test
