#include "civnav/displacement/frame_assembler.h"

#include <gtest/gtest.h>

namespace civnav::displacement {
namespace {

Observation Part(Screen screen, int n) {
  Observation o;
  for (int i = 0; i < n; ++i) o.spots.push_back({screen, i, {0.1 * i, 0.2}, 0.001});
  return o;
}

Observation Both() {
  Observation o = Part(Screen::kA, 2);
  const Observation b = Part(Screen::kB, 2);
  o.spots.insert(o.spots.end(), b.spots.begin(), b.spots.end());
  return o;
}

TEST(FrameAssembler, MessageWithBothScreensIsACompleteFrameAtOnce) {
  FrameAssembler a(2, true, true, 20000);
  std::vector<Frame> ready;
  a.Add(1, 1000, Both(), &ready);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_TRUE(ready[0].complete);
  EXPECT_EQ(ready[0].module, 1);
  EXPECT_EQ(ready[0].observation.spots.size(), 4u);
  EXPECT_EQ(a.pending(), 0);
}

TEST(FrameAssembler, PairsScreensWithinTheWindow) {
  FrameAssembler a(1, true, true, 20000);
  std::vector<Frame> ready;
  a.Add(0, 1000, Part(Screen::kA, 2), &ready);
  EXPECT_TRUE(ready.empty());
  EXPECT_EQ(a.pending(), 1);
  a.Add(0, 6000, Part(Screen::kB, 2), &ready);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_TRUE(ready[0].complete);
  EXPECT_EQ(ready[0].utime, 1000);
  EXPECT_EQ(ready[0].observation.spots.size(), 4u);
}

TEST(FrameAssembler, LateOtherScreenReleasesPartialFrames) {
  FrameAssembler a(1, true, true, 20000);
  std::vector<Frame> ready;
  a.Add(0, 1000, Part(Screen::kA, 2), &ready);
  a.Add(0, 100000, Part(Screen::kB, 2), &ready);  // 99 ms later: not the same frame
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_FALSE(ready[0].complete);
  EXPECT_EQ(ready[0].observation.spots.size(), 2u);
  a.Flush(&ready);
  ASSERT_EQ(ready.size(), 2u);
  EXPECT_EQ(ready[1].utime, 100000);
  EXPECT_FALSE(ready[1].complete);
}

TEST(FrameAssembler, SameScreenTwiceReleasesTheFirst) {
  FrameAssembler a(1, true, true, 20000);
  std::vector<Frame> ready;
  a.Add(0, 1000, Part(Screen::kA, 2), &ready);
  a.Add(0, 2000, Part(Screen::kA, 2), &ready);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_EQ(ready[0].utime, 1000);
  EXPECT_EQ(a.pending(), 1);
}

TEST(FrameAssembler, ModulesAreIndependent) {
  FrameAssembler a(2, true, true, 20000);
  std::vector<Frame> ready;
  a.Add(0, 1000, Part(Screen::kA, 2), &ready);
  a.Add(1, 1000, Part(Screen::kB, 2), &ready);
  EXPECT_TRUE(ready.empty());
  EXPECT_EQ(a.pending(), 2);
  EXPECT_THROW(a.Add(2, 1000, Part(Screen::kA, 1), &ready), std::out_of_range);
}

TEST(FrameAssembler, GeometryWithOneScreenCompletesOnThatScreen) {
  FrameAssembler a(1, false, true, 20000);  // no lasers on station B: screen A never lit
  std::vector<Frame> ready;
  a.Add(0, 1000, Part(Screen::kB, 2), &ready);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_TRUE(ready[0].complete);
}

}  // namespace
}  // namespace civnav::displacement
