#include "civnav/beacons/store.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace civnav::beacons {
namespace {

Beacon At(double x) {
  Beacon b;
  b.x = x;
  b.y = -x;
  b.sxx = b.syy = 1.0;
  return b;
}

TEST(Store, SetAndGetAcrossDepths) {
  Store s;
  MapRoot m;
  const uint32_t token = s.NewToken();
  EXPECT_EQ(s.Get(m, 0), nullptr);
  const std::vector<uint32_t> idx = {0, 15, 16, 511, 512, 100000, 3000000};
  for (uint32_t i : idx) s.Set(m, i, At(i), token);
  for (uint32_t i : idx) {
    const Beacon* b = s.Get(m, i);
    ASSERT_NE(b, nullptr) << i;
    EXPECT_EQ(b->x, static_cast<double>(i));
  }
  EXPECT_EQ(s.Get(m, 1), nullptr);
  EXPECT_EQ(s.Get(m, 99999), nullptr);
  EXPECT_EQ(s.Get(m, 4000000000u), nullptr);
}

TEST(Store, WriteInOneParticleNeverShowsInAnother) {
  Store s;
  MapRoot a;
  uint32_t ta = s.NewToken();
  for (uint32_t i = 0; i < 2000; ++i) s.Set(a, i, At(i), ta);
  // "Resample": b copies a's handle; both get fresh tokens.
  MapRoot b = a;
  ta = s.NewToken();
  const uint32_t tb = s.NewToken();
  s.Set(b, 7, At(-7), tb);
  s.Set(a, 1999, At(-1999), ta);
  s.Set(b, 5000, At(5000), tb);  // grows b only
  EXPECT_EQ(s.Get(a, 7)->x, 7.0);
  EXPECT_EQ(s.Get(b, 7)->x, -7.0);
  EXPECT_EQ(s.Get(a, 1999)->x, -1999.0);
  EXPECT_EQ(s.Get(b, 1999)->x, 1999.0);
  EXPECT_EQ(s.Get(a, 5000), nullptr);
  ASSERT_NE(s.Get(b, 5000), nullptr);
  // A second write by the same owner goes in place: b's nodes do not multiply.
  const size_t before = s.Allocated().Nodes();
  s.Set(b, 6, At(-6), tb);  // same leaf as 7
  EXPECT_EQ(s.Allocated().Nodes(), before);
  EXPECT_EQ(s.Get(a, 6)->x, 6.0);
}

TEST(Store, RandomisedAgainstCopiedVectors) {
  // 20 particles with copy-on-write maps against 20 plain vectors, through resamplings.
  std::mt19937 rng(42);
  Store s;
  const int P = 20, N = 3000;
  std::vector<MapRoot> maps(P);
  std::vector<uint32_t> tokens(P);
  std::vector<std::vector<double>> ref(P, std::vector<double>(N, 0.0));
  for (int p = 0; p < P; ++p) tokens[p] = s.NewToken();
  for (int step = 0; step < 200; ++step) {
    for (int p = 0; p < P; ++p) {
      for (int k = 0; k < 5; ++k) {
        const uint32_t i = rng() % N;
        const double v = step * 1000.0 + p + k * 0.1 + 1.0;
        s.Set(maps[p], i, At(v), tokens[p]);
        ref[p][i] = v;
      }
    }
    if (step % 10 == 9) {
      std::vector<MapRoot> m2(P);
      std::vector<std::vector<double>> r2(P);
      for (int p = 0; p < P; ++p) {
        const int src = static_cast<int>(rng() % 4);  // heavy duplication
        m2[p] = maps[src];
        r2[p] = ref[src];
      }
      maps = m2;
      ref = r2;
      for (int p = 0; p < P; ++p) tokens[p] = s.NewToken();
      s.Collect(maps, {});
    }
  }
  std::vector<const Beacon*> many;
  for (int i = 0; i < N; i += 7) {
    s.GetMany(maps, static_cast<uint32_t>(i), many);
    for (int p = 0; p < P; ++p) EXPECT_EQ(many[p], s.Get(maps[p], static_cast<uint32_t>(i)));
  }
  for (int p = 0; p < P; ++p) {
    for (int i = 0; i < N; ++i) {
      const Beacon* b = s.Get(maps[p], static_cast<uint32_t>(i));
      if (ref[p][i] == 0.0) {
        EXPECT_EQ(b, nullptr);
      } else {
        ASSERT_NE(b, nullptr);
        EXPECT_EQ(b->x, ref[p][i]);
      }
    }
  }
}

TEST(Store, ResampledParticlesShareAlmostEverything) {
  Store s;
  MapRoot a;
  const uint32_t t = s.NewToken();
  for (uint32_t i = 0; i < 10000; ++i) s.Set(a, i, At(i), t);
  const size_t one = s.Reachable({a}, {}).Nodes();
  // 100 copies of a, each then writes one beacon: each copies only its root-to-leaf path.
  std::vector<MapRoot> maps(100, a);
  for (auto& m : maps) s.Set(m, 1234, At(0.5), s.NewToken());
  const Store::Counts c = s.Reachable(maps, {});
  EXPECT_EQ(c.Nodes(), one + 99 * (a.depth + 1u));  // the old path is no longer reached
  EXPECT_LT(c.Nodes(), 2 * one);                    // vs 100x without sharing
  s.Collect(maps, {});
  EXPECT_EQ(s.Allocated().Nodes(), c.Nodes());
}

TEST(Store, PathsShareChunksAndCopyOnlyPrefixes) {
  Store s;
  PathRef a;
  for (int i = 0; i < 100; ++i) s.Append(a, Pose2{double(i), 0, 0});
  PathRef b = a, c = a;
  s.Append(a, Pose2{1000, 0, 0});
  s.Append(b, Pose2{2000, 0, 0});
  s.Append(c, Pose2{3000, 0, 0});
  const auto pa = s.Poses(a), pb = s.Poses(b), pc = s.Poses(c);
  ASSERT_EQ(pa.size(), 101u);
  ASSERT_EQ(pb.size(), 101u);
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(pa[i].x, i);
    EXPECT_EQ(pb[i].x, i);
    EXPECT_EQ(pc[i].x, i);
  }
  EXPECT_EQ(pa[100].x, 1000);
  EXPECT_EQ(pb[100].x, 2000);
  EXPECT_EQ(pc[100].x, 3000);
  EXPECT_EQ(s.Back(b).x, 2000);
  // 100 poses = 3 full chunks + 1 partial (4 chunks); a claimed in place, b and c copied the tail.
  EXPECT_EQ(s.Reachable({}, {a, b, c}).chunks, 6u);
}

TEST(Store, CollectFreesWhatNoParticleReaches) {
  Store s;
  std::vector<MapRoot> maps(10);
  for (int round = 0; round < 50; ++round) {
    for (auto& m : maps) {
      const uint32_t t = s.NewToken();
      for (uint32_t i = 0; i < 64; ++i) s.Set(m, i * 37, At(round), t);
    }
    s.Collect(maps, {});
  }
  EXPECT_EQ(s.Allocated().Nodes(), s.Reachable(maps, {}).Nodes());
  for (const auto& m : maps) EXPECT_EQ(s.Get(m, 37)->x, 49.0);
}

}  // namespace
}  // namespace civnav::beacons
