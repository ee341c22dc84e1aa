#include "civnav/displacement/frame_assembler.h"

#include <gtest/gtest.h>

namespace civnav::displacement {
namespace {

constexpr int64_t kWindow = 20000;    // 20 ms
constexpr int64_t kLatency = 500000;  // 0.5 s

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
  FrameAssembler a(2, true, true, kWindow, kLatency);
  std::vector<Frame> ready;
  a.Add(1, 1000, Both(), &ready);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_TRUE(ready[0].complete);
  EXPECT_EQ(ready[0].module, 1);
  EXPECT_EQ(ready[0].observation.spots.size(), 4u);
  EXPECT_EQ(a.pending(), 0);
}

TEST(FrameAssembler, PairsScreensWithinTheWindow) {
  FrameAssembler a(1, true, true, kWindow, kLatency);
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

TEST(FrameAssembler, TheFrameTimeDoesNotDependOnWhichHostWasFirst) {
  FrameAssembler a(1, true, true, kWindow, kLatency);
  std::vector<Frame> ready;
  a.Add(0, 6000, Part(Screen::kB, 2), &ready);  // B's host reports first, with its later time
  a.Add(0, 1000, Part(Screen::kA, 2), &ready);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_EQ(ready[0].utime, 1000);
  EXPECT_TRUE(ready[0].complete);
}

TEST(FrameAssembler, LateScreenBStillPairsAndFramesLeaveInOrder) {
  // Host B's parts arrive one frame late: A(0), A(1), B(0), A(2), B(1), B(2).
  FrameAssembler a(1, true, true, kWindow, kLatency);
  std::vector<Frame> ready;
  a.Add(0, 0, Part(Screen::kA, 2), &ready);
  a.Add(0, 100000, Part(Screen::kA, 2), &ready);
  a.Add(0, 5000, Part(Screen::kB, 2), &ready);
  a.Add(0, 200000, Part(Screen::kA, 2), &ready);
  a.Add(0, 105000, Part(Screen::kB, 2), &ready);
  a.Add(0, 205000, Part(Screen::kB, 2), &ready);
  ASSERT_EQ(ready.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(ready[k].utime, 100000 * k) << k;
    EXPECT_TRUE(ready[k].complete) << k;
    EXPECT_EQ(ready[k].observation.spots.size(), 4u) << k;
  }
}

TEST(FrameAssembler, MissingScreenIsReleasedPartialAfterTheLatency) {
  FrameAssembler a(1, true, true, kWindow, kLatency);
  std::vector<Frame> ready;
  a.Add(0, 0, Part(Screen::kA, 2), &ready);
  a.Add(0, 400000, Part(Screen::kA, 2), &ready);  // B's camera is silent
  EXPECT_TRUE(ready.empty());                     // still within the latency
  a.Add(0, 600000, Part(Screen::kA, 2), &ready);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_EQ(ready[0].utime, 0);
  EXPECT_FALSE(ready[0].complete);
  EXPECT_EQ(ready[0].observation.spots.size(), 2u);
  a.Flush(&ready);
  ASSERT_EQ(ready.size(), 3u);
  EXPECT_EQ(ready[1].utime, 400000);
  EXPECT_EQ(ready[2].utime, 600000);
  EXPECT_EQ(a.pending(), 0);
}

TEST(FrameAssembler, ACompleteFrameWaitsForAnOlderIncompleteOne) {
  FrameAssembler a(1, true, true, kWindow, kLatency);
  std::vector<Frame> ready;
  a.Add(0, 0, Part(Screen::kA, 2), &ready);
  a.Add(0, 100000, Both(), &ready);
  EXPECT_TRUE(ready.empty());  // released in utime order
  a.Add(0, 2000, Part(Screen::kB, 2), &ready);
  ASSERT_EQ(ready.size(), 2u);
  EXPECT_EQ(ready[0].utime, 0);
  EXPECT_EQ(ready[1].utime, 100000);
}

TEST(FrameAssembler, EmptyPartsAreIgnoredAndModulesAreIndependent) {
  FrameAssembler a(2, true, true, kWindow, kLatency);
  std::vector<Frame> ready;
  a.Add(0, 1000, Observation{}, &ready);
  EXPECT_EQ(a.pending(), 0);
  a.Add(0, 1000, Part(Screen::kA, 2), &ready);
  a.Add(1, 1000, Part(Screen::kB, 2), &ready);
  EXPECT_TRUE(ready.empty());
  EXPECT_EQ(a.pending(), 2);
  EXPECT_THROW(a.Add(2, 1000, Part(Screen::kA, 1), &ready), std::out_of_range);
  EXPECT_THROW(FrameAssembler(1, true, true, 10, 5), std::invalid_argument);
}

TEST(FrameAssembler, GeometryWithOneScreenCompletesOnThatScreen) {
  FrameAssembler a(1, false, true, kWindow, kLatency);  // no lasers on B: screen A never lit
  std::vector<Frame> ready;
  a.Add(0, 1000, Part(Screen::kB, 2), &ready);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_TRUE(ready[0].complete);
}

}  // namespace
}  // namespace civnav::displacement
