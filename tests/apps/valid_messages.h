// Reading what the programs write, for program tests: every message on a channel of a log, decoded
// over its whole event and valid by the runtime's rules (so finite and in range); TUM rows.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "civnav/runtime/validate.h"
#include "log_events.h"

namespace civnav::apps_test {

template <class T>
std::vector<T> ValidMessages(const std::vector<Event>& events, const std::string& channel) {
  std::vector<T> out;
  for (const Event& e : events) {
    if (e.channel != channel) continue;
    T m;
    EXPECT_EQ(m.decode(e.data.data(), 0, static_cast<int>(e.data.size())),
              static_cast<int>(e.data.size()));
    EXPECT_EQ(runtime::Validate(m), "") << channel;
    out.push_back(m);
  }
  return out;
}

/// One row of a TUM trajectory file (`t x y z qx qy qz qw`) into v: 8 numbers, all finite.
inline void ReadTumRow(const std::string& line, double v[8]) {
  EXPECT_EQ(std::sscanf(line.c_str(), "%lf %lf %lf %lf %lf %lf %lf %lf", &v[0], &v[1], &v[2], &v[3],
                        &v[4], &v[5], &v[6], &v[7]),
            8)
      << line;
  for (int i = 0; i < 8; ++i) EXPECT_TRUE(std::isfinite(v[i])) << line;
}

}  // namespace civnav::apps_test
