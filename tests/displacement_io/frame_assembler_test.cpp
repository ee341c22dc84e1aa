#include "civnav/displacement/frame_assembler.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

namespace civnav::displacement {
namespace {

constexpr int64_t kWindow = 20000;    // 20 ms
constexpr int64_t kLatency = 500000;  // 0.5 s
constexpr int64_t kSettle = kLatency + kWindow;

// n spots on `screen`; each spot's u carries `tag` so that a test can tell which part it came from.
Observation Part(Screen screen, int n, double tag = 0) {
  Observation o;
  for (int i = 0; i < n; ++i) o.spots.push_back({screen, i, {tag, 0.1 * i}, 0.001});
  return o;
}

Observation Both(double tag = 0) {
  Observation o = Part(Screen::kA, 2, tag);
  const Observation b = Part(Screen::kB, 2, tag);
  o.spots.insert(o.spots.end(), b.spots.begin(), b.spots.end());
  return o;
}

Observation Range(double r) {
  Observation o;
  o.range_m = r;
  o.range_sigma_m = 0.002;
  return o;
}

// The tags of a frame's spots, in order.
std::vector<double> Tags(const Frame& f) {
  std::vector<double> t;
  for (const auto& s : f.observation.spots) t.push_back(s.uv_m.x());
  return t;
}

TEST(FrameAssembler, MessageWithBothScreensIsACompleteFrameOnceSettled) {
  FrameAssembler a(2, true, true, kWindow, kLatency);
  std::vector<Frame> ready;
  EXPECT_EQ(a.Add(1, 1000, Both(), &ready), PartStatus::kPending);
  EXPECT_TRUE(ready.empty());  // a nearer part could still come within the latency
  a.Add(1, 1000 + kSettle, Part(Screen::kA, 2), &ready);
  EXPECT_TRUE(ready.empty());  // not yet more than latency + window past it
  a.Add(1, 1001 + kSettle, Part(Screen::kA, 2, 1), &ready);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_TRUE(ready[0].complete);
  EXPECT_EQ(ready[0].module, 1);
  EXPECT_EQ(ready[0].utime, 1000);
  EXPECT_EQ(ready[0].observation.spots.size(), 4u);
  EXPECT_EQ(a.pending(), 2);
}

TEST(FrameAssembler, PairsScreensWithinTheWindowWhicheverHostIsFirst) {
  for (bool b_first : {false, true}) {
    FrameAssembler a(1, true, true, kWindow, kLatency);
    std::vector<Frame> ready;
    if (b_first) a.Add(0, 6000, Part(Screen::kB, 2), &ready);
    a.Add(0, 1000, Part(Screen::kA, 2), &ready);
    if (!b_first) a.Add(0, 6000, Part(Screen::kB, 2), &ready);
    EXPECT_EQ(a.pending(), 2);
    a.Flush(&ready);
    ASSERT_EQ(ready.size(), 1u) << b_first;
    EXPECT_TRUE(ready[0].complete);
    EXPECT_EQ(ready[0].utime, 1000);  // the smallest utime of its parts
    ASSERT_EQ(ready[0].observation.spots.size(), 4u);
    EXPECT_EQ(ready[0].observation.spots[0].screen, Screen::kA);  // parts in utime order
    EXPECT_EQ(a.pending(), 0);
  }
}

TEST(FrameAssembler, PairsNearestInTimeNotFirstFit) {
  // The case: A(0 ms) and A(15 ms) pending, B(14 ms) joins A(15), in every order.
  const int64_t t[3] = {0, 15000, 14000};
  const Observation parts[3] = {Part(Screen::kA, 2, 0), Part(Screen::kA, 2, 15),
                                Part(Screen::kB, 2, 14)};
  std::vector<int> order = {0, 1, 2};
  do {
    FrameAssembler a(1, true, true, kWindow, kLatency);
    std::vector<Frame> ready;
    for (int i : order) a.Add(0, t[i], parts[i], &ready);
    a.Flush(&ready);
    ASSERT_EQ(ready.size(), 2u);
    EXPECT_EQ(ready[0].utime, 0);
    EXPECT_FALSE(ready[0].complete);
    EXPECT_EQ(Tags(ready[0]), (std::vector<double>{0, 0}));
    EXPECT_EQ(ready[1].utime, 14000);
    EXPECT_TRUE(ready[1].complete);
    EXPECT_EQ(Tags(ready[1]), (std::vector<double>{14, 14, 15, 15}));
  } while (std::next_permutation(order.begin(), order.end()));
}

TEST(FrameAssembler, InterleavedLateScreenBStillPairsAndFramesLeaveInOrder) {
  // Host B's parts arrive one frame late: A(0), A(1), B(0), A(2), B(1), B(2).
  FrameAssembler a(1, true, true, kWindow, kLatency);
  std::vector<Frame> ready;
  for (const auto& [t, s] : std::vector<std::pair<int64_t, Screen>>{{0, Screen::kA},
                                                                    {100000, Screen::kA},
                                                                    {5000, Screen::kB},
                                                                    {200000, Screen::kA},
                                                                    {105000, Screen::kB},
                                                                    {205000, Screen::kB}})
    EXPECT_EQ(a.Add(0, t, Part(s, 2), &ready), PartStatus::kPending) << t;
  EXPECT_TRUE(ready.empty());
  a.Add(0, 5000 + kSettle + 1, Part(Screen::kA, 2), &ready);  // settles the first frame only
  ASSERT_EQ(ready.size(), 1u);
  a.Flush(&ready);
  ASSERT_EQ(ready.size(), 4u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(ready[k].utime, 100000 * k) << k;
    EXPECT_TRUE(ready[k].complete) << k;
    EXPECT_EQ(ready[k].observation.spots.size(), 4u) << k;
  }
  EXPECT_FALSE(ready[3].complete);
}

TEST(FrameAssembler, MissingScreenIsReleasedPartialAfterTheLatency) {
  FrameAssembler a(1, true, true, kWindow, kLatency);
  std::vector<Frame> ready;
  a.Add(0, 0, Part(Screen::kA, 2), &ready);
  a.Add(0, 400000, Part(Screen::kA, 2), &ready);  // B's camera is silent
  a.Add(0, kSettle, Part(Screen::kA, 2), &ready);
  EXPECT_TRUE(ready.empty());  // still within latency + window
  a.Add(0, kSettle + 1, Part(Screen::kA, 2, 1), &ready);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_EQ(ready[0].utime, 0);
  EXPECT_FALSE(ready[0].complete);
  EXPECT_EQ(ready[0].observation.spots.size(), 2u);
  a.Flush(&ready);
  ASSERT_EQ(ready.size(), 4u);
  EXPECT_EQ(ready[1].utime, 400000);
  EXPECT_EQ(ready[2].utime, kSettle);
  EXPECT_EQ(ready[3].utime, kSettle + 1);
  EXPECT_EQ(a.pending(), 0);
}

TEST(FrameAssembler, APartForAReleasedFrameIsLateNotDropped) {
  FrameAssembler a(1, true, true, kWindow, kLatency);
  std::vector<Frame> ready;
  a.Add(0, 0, Part(Screen::kA, 2), &ready);
  a.Add(0, 1000000, Part(Screen::kA, 2), &ready);  // settles A(0), partial
  ASSERT_EQ(ready.size(), 1u);
  // Its B arrives after the frame left: it would have joined it, so it is late.
  EXPECT_EQ(a.Add(0, 3000, Part(Screen::kB, 2), &ready), PartStatus::kLate);
  // So is anything older than a released frame, and anything within the window of it.
  EXPECT_EQ(a.Add(0, -5000, Part(Screen::kB, 2), &ready), PartStatus::kLate);
  EXPECT_EQ(a.Add(0, kWindow, Part(Screen::kB, 2), &ready), PartStatus::kLate);
  // Beyond the window of the released frame a part is new, however late it came.
  // (Already settled by the module's clock, it leaves at once, before A(1 s).)
  EXPECT_EQ(a.Add(0, kWindow + 1, Part(Screen::kB, 2), &ready), PartStatus::kPending);
  EXPECT_EQ(a.pending(), 1);
  a.Flush(&ready);
  ASSERT_EQ(ready.size(), 3u);
  EXPECT_EQ(ready[1].utime, kWindow + 1);
  EXPECT_EQ(ready[2].utime, 1000000);
  // After Flush every part older than the released ones is late.
  EXPECT_EQ(a.Add(0, 999999, Both(), &ready), PartStatus::kLate);
}

TEST(FrameAssembler, SameUtimeAndScreenIsAConflict) {
  FrameAssembler a(1, true, true, kWindow, kLatency);
  std::vector<Frame> ready;
  EXPECT_EQ(a.Add(0, 1000, Part(Screen::kA, 2), &ready), PartStatus::kPending);
  EXPECT_EQ(a.Add(0, 1000, Part(Screen::kA, 1, 7), &ready), PartStatus::kConflict);
  EXPECT_EQ(a.Add(0, 1000, Both(), &ready), PartStatus::kConflict);
  EXPECT_EQ(a.Add(0, 1000, Part(Screen::kB, 2), &ready), PartStatus::kPending);
  EXPECT_EQ(a.pending(), 2);
}

TEST(FrameAssembler, ADistanceReadingJoinsItsFrameWheneverItArrivesWithinTheLatency) {
  FrameAssembler a({{true, true, true}}, kWindow, kLatency);
  std::vector<Frame> ready;
  a.Add(0, 0, Both(1), &ready);
  a.Add(0, 100000, Both(2), &ready);
  a.Add(0, 400000, Both(3), &ready);
  a.Add(0, 101000, Range(100.5), &ready);  // 300 ms after its spots: still joins them
  a.Add(0, 2000000, Both(4), &ready);
  ASSERT_EQ(ready.size(), 3u);
  EXPECT_FALSE(ready[0].complete);  // the meter's reading for t = 0 never came
  EXPECT_FALSE(ready[0].observation.range_m);
  EXPECT_EQ(ready[1].utime, 100000);
  EXPECT_TRUE(ready[1].complete);
  ASSERT_TRUE(ready[1].observation.range_m);
  EXPECT_DOUBLE_EQ(*ready[1].observation.range_m, 100.5);
  EXPECT_DOUBLE_EQ(ready[1].observation.range_sigma_m, 0.002);
  EXPECT_FALSE(ready[2].complete);
  // The reading for t = 0 arrives after its frame left: counted as late.
  EXPECT_EQ(a.Add(0, 500, Range(100.4), &ready), PartStatus::kLate);
}

TEST(FrameAssembler, ReleasedFramesAreTheSameForEveryArrivalOrder) {
  // Screens A and B, a distance meter, jittered clocks, one B missing, one reading between two
  // frames; every arrival order of these parts (all within the latency) gives the same frames.
  struct P {
    int64_t utime;
    Observation part;
  };
  const std::vector<P> parts = {{0, Part(Screen::kA, 2, 0)},
                                {15000, Part(Screen::kA, 2, 15)},
                                {14000, Part(Screen::kB, 2, 14)},
                                {9000, Range(100.009)},
                                {100000, Part(Screen::kA, 2, 100)},
                                {118000, Part(Screen::kB, 2, 118)},
                                {112000, Range(100.112)}};
  std::vector<int> order(parts.size());
  std::iota(order.begin(), order.end(), 0);
  std::vector<Frame> reference;
  int orders = 0;
  do {
    FrameAssembler a({{true, true, true}}, kWindow, kLatency);
    std::vector<Frame> ready;
    for (int i : order)
      ASSERT_EQ(a.Add(0, parts[i].utime, parts[i].part, &ready), PartStatus::kPending);
    ASSERT_TRUE(ready.empty());
    a.Add(0, 10000000, Part(Screen::kA, 2, 9), &ready);  // settles them all
    ASSERT_EQ(ready.size(), 3u);
    if (orders++ == 0) {
      reference = ready;
      continue;
    }
    for (size_t k = 0; k < ready.size(); ++k) {
      ASSERT_EQ(ready[k].utime, reference[k].utime) << k;
      ASSERT_EQ(ready[k].complete, reference[k].complete) << k;
      ASSERT_EQ(Tags(ready[k]), Tags(reference[k])) << k;
      ASSERT_EQ(ready[k].observation.range_m, reference[k].observation.range_m) << k;
    }
  } while (std::next_permutation(order.begin(), order.end()));
  EXPECT_EQ(orders, 5040);
  // And the frames are the nearest pairing: R(9) and B(14) go with A(15); A(0) alone.
  EXPECT_EQ(reference[0].utime, 0);
  EXPECT_FALSE(reference[0].observation.range_m);
  EXPECT_EQ(reference[1].utime, 9000);
  EXPECT_TRUE(reference[1].complete);
  EXPECT_EQ(Tags(reference[1]), (std::vector<double>{14, 14, 15, 15}));
  EXPECT_EQ(reference[2].utime, 100000);
  EXPECT_EQ(Tags(reference[2]), (std::vector<double>{100, 100, 118, 118}));
  EXPECT_DOUBLE_EQ(reference[2].observation.range_m.value_or(0), 100.112);
  EXPECT_TRUE(reference[2].complete);
}

TEST(FrameAssembler, EmptyPartsAreIgnoredAndModulesAreIndependent) {
  FrameAssembler a(2, true, true, kWindow, kLatency);
  std::vector<Frame> ready;
  EXPECT_EQ(a.Add(0, 1000, Observation{}, &ready), PartStatus::kIgnored);
  EXPECT_EQ(a.pending(), 0);
  a.Add(0, 1000, Part(Screen::kA, 2), &ready);
  a.Add(1, 1000, Part(Screen::kB, 2), &ready);
  a.Add(1, 1000 + 10 * kSettle, Part(Screen::kB, 2), &ready);  // module 1's clock only
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_EQ(ready[0].module, 1);
  EXPECT_EQ(a.pending(), 2);
  a.Add(0, 2000, Part(Screen::kB, 2), &ready);
  a.Add(1, 1000 + 10 * kSettle + 5, Part(Screen::kA, 2), &ready);
  a.Flush(&ready);  // over all modules in utime order
  ASSERT_EQ(ready.size(), 3u);
  EXPECT_EQ(ready[1].module, 0);
  EXPECT_EQ(ready[1].utime, 1000);
  EXPECT_TRUE(ready[1].complete);
  EXPECT_EQ(ready[2].module, 1);
  EXPECT_EQ(ready[2].utime, 1000 + 10 * kSettle);
  EXPECT_THROW(a.Add(2, 1000, Part(Screen::kA, 1), &ready), std::out_of_range);
  EXPECT_THROW(FrameAssembler(1, true, true, 10, 5), std::invalid_argument);
  EXPECT_THROW(FrameAssembler(0, true, true, 5, 10), std::invalid_argument);
}

TEST(FrameAssembler, NegativeUtimesPairLikeAnyOther) {
  FrameAssembler a(1, true, true, kWindow, kLatency);
  std::vector<Frame> ready;
  a.Add(0, -3000000, Part(Screen::kA, 2), &ready);
  a.Add(0, -2995000, Part(Screen::kB, 2), &ready);
  EXPECT_TRUE(ready.empty());
  a.Flush(&ready);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_TRUE(ready[0].complete);
  EXPECT_EQ(ready[0].utime, -3000000);
}

TEST(FrameAssembler, GeometryWithOneScreenCompletesOnThatScreen) {
  FrameAssembler a(1, false, true, kWindow, kLatency);  // no lasers on B: screen A never lit
  std::vector<Frame> ready;
  a.Add(0, 1000, Part(Screen::kB, 2), &ready);
  a.Flush(&ready);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_TRUE(ready[0].complete);
}

TEST(FrameAssembler, AnEndlessClusterIsSettledByForce) {
  // Parts 15 ms apart with a 20 ms window chain without end; memory stays bounded.
  FrameAssembler a(1, true, true, kWindow, kLatency);
  std::vector<Frame> ready;
  for (int i = 0; i < 1000; ++i)
    a.Add(0, 15000 * i, Part(i % 2 ? Screen::kB : Screen::kA, 2), &ready);
  EXPECT_LE(a.pending(), static_cast<int>(FrameAssembler::kMaxPendingParts));
  EXPECT_FALSE(ready.empty());
  for (size_t k = 1; k < ready.size(); ++k) EXPECT_LT(ready[k - 1].utime, ready[k].utime);
}

}  // namespace
}  // namespace civnav::displacement
