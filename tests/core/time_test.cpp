#include "civnav/core/time.h"

#include <limits>

#include <gtest/gtest.h>

namespace civnav {
namespace {

TEST(TimeTest, KnownInstants) {
  EXPECT_EQ(UtimeToIso8601(0), "1970-01-01T00:00:00.000000Z");
  EXPECT_EQ(UtimeToIso8601(1), "1970-01-01T00:00:00.000001Z");
  EXPECT_EQ(UtimeToIso8601(1797195425123456), "2026-12-13T20:57:05.123456Z");
  EXPECT_EQ(UtimeToIso8601(1709208000000000), "2024-02-29T12:00:00.000000Z");
  EXPECT_EQ(UtimeToIso8601(951868800000000 - 1), "2000-02-29T23:59:59.999999Z");
  EXPECT_EQ(UtimeToIso8601(4102444800000000), "2100-01-01T00:00:00.000000Z");
}

TEST(TimeTest, BeforeTheEpoch) {
  EXPECT_EQ(UtimeToIso8601(-1), "1969-12-31T23:59:59.999999Z");
  EXPECT_EQ(UtimeToIso8601(-14182940000000), "1969-07-20T20:17:40.000000Z");
  EXPECT_EQ(UtimeToIso8601(-14182940000001), "1969-07-20T20:17:39.999999Z");
}

TEST(TimeTest, ExtremesDoNotOverflow) {
  EXPECT_FALSE(UtimeToIso8601(std::numeric_limits<int64_t>::min()).empty());
  EXPECT_FALSE(UtimeToIso8601(std::numeric_limits<int64_t>::max()).empty());
}

TEST(TimeTest, NowIsAfter2024) {
  EXPECT_GT(NowUtime(), 1704067200000000);  // 2024-01-01
}

}  // namespace
}  // namespace civnav
