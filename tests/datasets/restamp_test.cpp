#include "civnav/datasets/restamp.h"

#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace civnav::datasets {
namespace {

std::vector<int64_t> Restamp(MonotonicRestamper& r, const std::vector<int64_t>& in) {
  std::vector<int64_t> out;
  for (int64_t t : in) out.push_back(r.Next(t));
  return out;
}

TEST(MonotonicRestamperTest, IncreasingStampsPassUnchanged) {
  MonotonicRestamper r;
  EXPECT_EQ(Restamp(r, {5, 10, 11, 1000}), (std::vector<int64_t>{5, 10, 11, 1000}));
  EXPECT_EQ(r.records(), 4);
  EXPECT_EQ(r.restamped(), 0);
}

TEST(MonotonicRestamperTest, ClampKeepsRecordedTimesOnceAheadAgain) {
  MonotonicRestamper r(RestampPolicy::kClamp, 1);
  // A backwards step (150 after 200) and a repeat (300, 300).
  EXPECT_EQ(Restamp(r, {100, 200, 150, 300, 300, 400}),
            (std::vector<int64_t>{100, 200, 201, 300, 301, 400}));
  EXPECT_EQ(r.restamped(), 2);
}

TEST(MonotonicRestamperTest, ShiftKeepsIntervalsAfterAClockReset) {
  MonotonicRestamper r(RestampPolicy::kShift, 100);
  // The clock restarts at 0 after 1000: the intervals after the reset (10, 20) are kept.
  EXPECT_EQ(Restamp(r, {900, 1000, 0, 10, 30}), (std::vector<int64_t>{900, 1000, 1100, 1110, 1130}));
  EXPECT_EQ(r.restamped(), 3);
}

TEST(MonotonicRestamperTest, AllZeroStampsBecomeEvenlySpaced) {
  MonotonicRestamper r(RestampPolicy::kClamp, 50000);
  EXPECT_EQ(Restamp(r, {0, 0, 0, 0}), (std::vector<int64_t>{0, 50000, 100000, 150000}));
  EXPECT_EQ(r.restamped(), 3);
}

TEST(MonotonicRestamperTest, RejectsANonPositiveStep) {
  EXPECT_THROW(MonotonicRestamper(RestampPolicy::kClamp, 0), std::invalid_argument);
}

}  // namespace
}  // namespace civnav::datasets
