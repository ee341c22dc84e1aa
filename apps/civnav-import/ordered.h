// Messages of several channels gathered and written in time order: an importer that reads each
// channel from its own file (plaza) or a reader that yields them interleaved (rawlog) hands them
// here, and Flush writes them sorted by utime (stable: equal utimes keep the order they were added
// in), so that the log replays like a recording.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "importer.h"

namespace civnav::import {

class OrderedOutput {
 public:
  template <class T>
  void Add(const std::string& channel, const T& msg) {
    events_.push_back({msg.utime, [channel, msg](Output& out) { out.Write(channel, msg); }});
    ++counts_[channel];
  }

  /// Writes every message added so far, in utime order, and forgets them.
  void Flush(Output& out) {
    std::stable_sort(events_.begin(), events_.end(),
                     [](const Event& a, const Event& b) { return a.utime < b.utime; });
    for (const auto& e : events_) e.write(out);
    events_.clear();
  }

  /// Messages added per channel (not reset by Flush).
  const std::map<std::string, int64_t>& counts() const { return counts_; }

  /// "CHANNEL n, CHANNEL n".
  std::string CountsText() const {
    std::string s;
    for (const auto& [channel, n] : counts_) {
      s += (s.empty() ? "" : ", ") + channel + " " + std::to_string(n);
    }
    return s;
  }

 private:
  struct Event {
    int64_t utime;
    std::function<void(Output&)> write;
  };
  std::vector<Event> events_;
  std::map<std::string, int64_t> counts_;
};

}  // namespace civnav::import
