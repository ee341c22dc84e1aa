// The tag filter on a known map (hand-made ranges), its trilateration baseline, the SE(2) site
// alignment, bad-input counting and the saved-map reader.
#include "civnav/beacons/tags.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <stdexcept>

#include <unistd.h>

#include <gtest/gtest.h>
#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/maps/CBeaconMap.h>
#include <mrpt/serialization/CArchive.h>

#include "civnav/beacons/align.h"
#include "civnav/beacons/map_file.h"

namespace civnav::beacons {
namespace {

constexpr double kDz = 1.5;

std::vector<KnownBeacon> Square() {
  // Five beacons on a 20 m site, each known to 5 cm.
  const double s2 = 0.05 * 0.05;
  return {{10, 0, 0, s2, 0, s2},
          {11, 20, 0, s2, 0, s2},
          {12, 20, 20, s2, 0, s2},
          {13, 0, 20, s2, 0, s2},
          {14, 10, 25, s2, 0, s2}};
}

TagFilterSettings Settings() {
  TagFilterSettings s;
  s.particles = 400;
  s.seed = 3;
  s.range = RangeModel{kDz, 0.1, 0.05, 150.0};
  return s;
}

std::vector<TagRange> RangesFrom(double x, double y, const std::vector<KnownBeacon>& map,
                                 std::mt19937_64& rng, double sigma) {
  std::normal_distribution<double> n(0.0, 1.0);  // scaled: sigma may be 0 (exact ranges)
  std::vector<TagRange> out;
  for (const KnownBeacon& b : map) {
    out.push_back({b.id, std::sqrt((b.x - x) * (b.x - x) + (b.y - y) * (b.y - y) + kDz * kDz) +
                             sigma * n(rng)});
  }
  return out;
}

TEST(TagTracker, ConvergesOnAStillTag) {
  TagTracker t(Settings(), Square());
  std::mt19937_64 rng(1);
  TagEstimate e;
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE(t.Update(7, 1000000 + 500000 * k, RangesFrom(3, 4, Square(), rng, 0.1), &e));
  }
  EXPECT_EQ(e.tag, 7);
  EXPECT_NEAR(e.x, 3.0, 0.15);
  EXPECT_NEAR(e.y, 4.0, 0.15);
  EXPECT_GT(e.sxx, 0.0);
  EXPECT_LT(e.sxx + e.syy, 0.1);
  EXPECT_EQ(t.counters().epochs, 20u);
  EXPECT_EQ(t.counters().initialisations, 1u);
  EXPECT_GT(t.counters().resamplings, 0u);
}

TEST(TagTracker, OneWrongBeaconRangeDoesNotDragIt) {
  TagTracker t(Settings(), Square());
  std::mt19937_64 rng(2);
  TagEstimate e;
  for (int k = 0; k < 20; ++k) {
    std::vector<TagRange> r = RangesFrom(12, 7, Square(), rng, 0.1);
    r[2].range_m += 6.0;  // beacon 12 reads 6 m long every time (NLOS)
    ASSERT_TRUE(t.Update(0, 500000 * k, r, &e));
  }
  EXPECT_NEAR(e.x, 12.0, 0.3);
  EXPECT_NEAR(e.y, 7.0, 0.3);
  EXPECT_GT(t.counters().outliers, 15u);  // the wrong range judged an outlier nearly every epoch
  // The baseline's least squares is dragged by the same range (it has no outlier model with five
  // ranges: one dropped at most 25 %, which it does when the fit is inconsistent).
}

TEST(TagTracker, FollowsAWalkingTag) {
  TagTracker t(Settings(), Square());
  std::mt19937_64 rng(3);
  double sum2 = 0.0;
  int n = 0;
  for (int k = 0; k < 60; ++k) {
    const double x = 2.0 + 0.6 * k * 0.25, y = 5.0 + 0.6 * k * 0.15;  // ~0.7 m per 0.5 s
    TagEstimate e;
    ASSERT_TRUE(t.Update(1, 500000 * k, RangesFrom(x, y, Square(), rng, 0.1), &e));
    if (k >= 5) {
      sum2 += (e.x - x) * (e.x - x) + (e.y - y) * (e.y - y);
      ++n;
    }
  }
  EXPECT_LT(std::sqrt(sum2 / n), 0.2);
}

TEST(TagTracker, SameSeedSameEstimates) {
  TagEstimate a, b;
  for (TagEstimate* out : {&a, &b}) {
    TagTracker t(Settings(), Square());
    std::mt19937_64 rng(4);
    for (int k = 0; k < 5; ++k) t.Update(2, 500000 * k, RangesFrom(5, 5, Square(), rng, 0.1), out);
  }
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.syy, b.syy);
}

TEST(TagTracker, BadInputIsCountedNeverUsed) {
  TagTracker t(Settings(), Square());
  std::mt19937_64 rng(5);
  TagEstimate e;
  std::vector<TagRange> r = RangesFrom(5, 5, Square(), rng, 0.1);
  r.push_back({99, 10.0});                                      // unknown beacon
  r.push_back({10, std::numeric_limits<double>::quiet_NaN()});  // NaN
  r.push_back({11, -1.0});                                      // negative
  r.push_back({12, 1000.0});                                    // beyond max_range_m
  ASSERT_TRUE(t.Update(0, 2000000, r, &e));
  EXPECT_TRUE(std::isfinite(e.x) && std::isfinite(e.y));
  EXPECT_EQ(t.counters().ranges, 5u);
  EXPECT_EQ(t.counters().unknown_beacon, 1u);
  EXPECT_EQ(t.counters().nonfinite_range, 1u);
  EXPECT_EQ(t.counters().bad_range, 2u);  // negative, too long
  // Older than the tag's last epoch: counted, no estimate. Another tag has its own clock.
  EXPECT_FALSE(t.Update(0, 1000000, RangesFrom(5, 5, Square(), rng, 0.1), &e));
  EXPECT_EQ(t.counters().out_of_order, 1u);
  EXPECT_TRUE(t.Update(1, 1000000, RangesFrom(5, 5, Square(), rng, 0.1), &e));
  // Nothing usable: an empty epoch.
  EXPECT_FALSE(t.Update(0, 3000000, {{99, 3.0}}, &e));
  EXPECT_EQ(t.counters().empty_epochs, 1u);
  EXPECT_EQ(t.counters().unknown_beacon, 2u);
  EXPECT_EQ(t.counters().epochs, 2u);
  EXPECT_EQ(t.Tags(), (std::vector<int32_t>{0, 1}));
  // An invalid map entry is refused at construction.
  std::vector<KnownBeacon> bad = Square();
  bad[0].x = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(TagTracker(Settings(), bad), std::invalid_argument);
}

TEST(TagTracker, TrilaterationBaseline) {
  TagTracker t(Settings(), Square());
  std::mt19937_64 rng(6);
  TagEstimate e;
  ASSERT_TRUE(t.Trilaterate(0, 0, RangesFrom(6, 13, Square(), rng, 0.0), &e));
  EXPECT_NEAR(e.x, 6.0, 1e-3);
  EXPECT_NEAR(e.y, 13.0, 1e-3);
  ASSERT_TRUE(t.Trilaterate(0, 0, RangesFrom(6, 13, Square(), rng, 0.1), &e));
  EXPECT_NEAR(e.x, 6.0, 0.3);
  EXPECT_NEAR(e.y, 13.0, 0.3);
  // Two beacons cannot fix a point (too few), nor can unknown ones.
  std::vector<TagRange> two = RangesFrom(6, 13, Square(), rng, 0.0);
  two.resize(2);
  EXPECT_FALSE(t.Trilaterate(0, 0, two, &e));
  EXPECT_FALSE(t.Trilaterate(0, 0, {{98, 3}, {99, 4}, {97, 5}}, &e));
  EXPECT_EQ(t.counters().toa_fixes, 2u);
  EXPECT_EQ(t.counters().toa_failed, 2u);
  EXPECT_EQ(t.counters().unknown_beacon, 0u);  // the baseline does not count input
}

TEST(Align, RecoversAKnownRotationAndTranslation) {
  const Rigid2 truth{4.0, -7.5, 0.6};
  std::vector<std::pair<double, double>> from, to;
  for (const KnownBeacon& b : Square()) {
    double x, y;
    truth.Apply(b.x, b.y, &x, &y);
    from.push_back({b.x, b.y});
    to.push_back({x, y});
  }
  Rigid2 r;
  double rms = 1.0;
  ASSERT_TRUE(FitRigid2(from, to, &r, &rms));
  EXPECT_NEAR(r.theta, 0.6, 1e-12);
  EXPECT_NEAR(r.tx, 4.0, 1e-9);
  EXPECT_NEAR(r.ty, -7.5, 1e-9);
  EXPECT_LT(rms, 1e-9);
  // A covariance elongated along x turns with the map.
  double sxx = 4.0, sxy = 0.0, syy = 1.0;
  r.Rotate(&sxx, &sxy, &syy);
  EXPECT_NEAR(sxx + syy, 5.0, 1e-12);
  EXPECT_NEAR(sxy, std::cos(0.6) * std::sin(0.6) * 3.0, 1e-12);
  // Not determined: one point, or all at one place.
  EXPECT_FALSE(FitRigid2({{1, 1}}, {{2, 2}}, &r, &rms));
  EXPECT_FALSE(FitRigid2({{1, 1}, {1, 1}}, {{2, 2}, {3, 3}}, &r, &rms));
}

TEST(MapFile, ReadsTheCsvAndTheMrptFilesBeaconSlamWrites) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("civnav_map_file_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "beacons.csv");
    f << "id,x,y,z,sxx,sxy,syy,state,ranges\n"
         "3,1.5,-2,0,0.01,0.001,0.02,converged,10\n"
         "4,nan,nan,0,nan,nan,nan,gathering,2\n"
         "5,10,20,0,0,0,0,converged,4\n";
  }
  std::vector<KnownBeacon> m = LoadBeaconMap((dir / "beacons.csv").string(), 0.05);
  ASSERT_EQ(m.size(), 2u);  // the gathering beacon has no position
  EXPECT_EQ(m[0].id, 3);
  EXPECT_EQ(m[0].x, 1.5);
  EXPECT_EQ(m[0].sxy, 0.001);
  EXPECT_EQ(m[0].syy, 0.02);
  EXPECT_EQ(m[1].sxx, 0.05 * 0.05);  // floored
  {
    mrpt::maps::CBeaconMap bm;
    mrpt::maps::CBeacon b;
    b.m_ID = 8;
    b.m_typePDF = mrpt::maps::CBeacon::pdfGauss;
    b.m_locationGauss.mean = mrpt::poses::CPoint3D(-3, 4, 1);
    b.m_locationGauss.cov.setZero();
    b.m_locationGauss.cov(0, 0) = 0.3;
    b.m_locationGauss.cov(1, 1) = 0.4;
    bm.push_back(b);
    mrpt::io::CFileOutputStream f((dir / "beacons.mrpt").string());
    auto arch = mrpt::serialization::archiveFrom(f);
    arch << bm;
  }
  m = LoadBeaconMap((dir / "beacons.mrpt").string(), 0.05);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].id, 8);
  EXPECT_EQ(m[0].x, -3.0);
  EXPECT_EQ(m[0].syy, 0.4);
  {
    std::ofstream f(dir / "dup.csv");
    f << "id,x,y,sxx,sxy,syy\n1,0,0,1,0,1\n1,2,2,1,0,1\n";
  }
  EXPECT_THROW(LoadBeaconMap((dir / "dup.csv").string(), 0.0), std::runtime_error);
  {
    std::ofstream f(dir / "bad.csv");
    f << "id,x,y,sxx,sxy,syy\n1,zero,0,1,0,1\n";
  }
  EXPECT_THROW(LoadBeaconMap((dir / "bad.csv").string(), 0.0), std::runtime_error);
  EXPECT_THROW(LoadBeaconMap((dir / "missing.mrpt").string(), 0.0), std::runtime_error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace civnav::beacons
