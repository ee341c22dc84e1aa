// Recordings whose clocks run backwards or stand still (CARMEN logs, MRPT rawlogs) become strictly
// increasing utimes, so that the runtime's ordering rules accept every record and none is lost.
#pragma once

#include <cstdint>

namespace civnav::datasets {

/// How a stamp that is not later than the previous one is replaced.
enum class RestampPolicy {
  /// Replace it by the previous stamp plus `step_us`; later stamps keep their own values once they
  /// are ahead again. Right for jitter: every record keeps its recorded time where it can.
  kClamp,
  /// Shift it and every later stamp by the same offset, so that it lands `step_us` after the
  /// previous
  /// one. Right for a clock that was reset: the intervals after the reset are kept.
  kShift,
};

/// Turns a sequence of recorded stamps into a strictly increasing one, counting what it changed.
class MonotonicRestamper {
 public:
  /// `step_us` (> 0) is the spacing given to a stamp that had to be replaced.
  explicit MonotonicRestamper(RestampPolicy policy = RestampPolicy::kClamp, int64_t step_us = 1);

  /// The stamp to publish for a record stamped `utime`, given every earlier record.
  int64_t Next(int64_t utime);

  /// Records seen, and how many of them got a stamp other than their own.
  int64_t records() const { return records_; }
  int64_t restamped() const { return restamped_; }

 private:
  RestampPolicy policy_;
  int64_t step_us_;
  int64_t offset_us_ = 0;
  bool have_last_ = false;
  int64_t last_ = 0;
  int64_t records_ = 0;
  int64_t restamped_ = 0;
};

}  // namespace civnav::datasets
