#include "civnav/datasets/restamp.h"

#include <stdexcept>

namespace civnav::datasets {

MonotonicRestamper::MonotonicRestamper(RestampPolicy policy, int64_t step_us)
    : policy_(policy), step_us_(step_us) {
  if (step_us <= 0) throw std::invalid_argument("MonotonicRestamper: step_us must be > 0");
}

int64_t MonotonicRestamper::Next(int64_t utime) {
  ++records_;
  int64_t out = policy_ == RestampPolicy::kShift ? utime + offset_us_ : utime;
  if (have_last_ && out <= last_) {
    const int64_t wanted = last_ + step_us_;
    if (policy_ == RestampPolicy::kShift) offset_us_ += wanted - out;
    out = wanted;
  }
  if (out != utime) ++restamped_;
  have_last_ = true;
  last_ = out;
  return out;
}

}  // namespace civnav::datasets
