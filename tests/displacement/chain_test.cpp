#include <gtest/gtest.h>
TEST(Placeholder, Empty) { EXPECT_TRUE(true); }
