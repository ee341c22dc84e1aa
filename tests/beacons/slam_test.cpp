#include "civnav/beacons/slam.h"

#include <gtest/gtest.h>
#include <mrpt/bayes/CParticleFilterCapable.h>
#include <mrpt/random/RandomGenerators.h>

#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <vector>

#include "beacon_sim.h"

namespace civnav::beacons {
namespace {

using testing::FourBeacons;
using testing::SimBeacon;
using testing::SimOptions;

BeaconSlamSettings Settings(int particles = 200) {
  BeaconSlamSettings s;
  s.particles = particles;
  s.seed = 3;
  s.range.sigma_m = 0.1;
  s.calibration.enabled = false;
  return s;
}

double MaxError(const BeaconSlam& slam, const std::vector<SimBeacon>& truth) {
  std::map<int32_t, SimBeacon> by_id;
  for (const auto& b : truth) by_id[b.id] = b;
  double worst = 0.0;
  for (const BeaconEstimate& e : slam.Map()) {
    if (e.state == BeaconState::kGathering) return INFINITY;
    worst = std::max(worst, std::hypot(e.x - by_id[e.id].x, e.y - by_id[e.id].y));
  }
  return worst;
}

// Largest beacon error after the rigid SE(2) fit of the estimates onto the truth (range-only
// data cannot observe a rotation about the start).
double AlignedMaxError(const BeaconSlam& slam, const std::vector<SimBeacon>& truth) {
  std::map<int32_t, SimBeacon> by_id;
  for (const auto& b : truth) by_id[b.id] = b;
  const auto map = slam.Map();
  double ex = 0, ey = 0, tx = 0, ty = 0;
  for (const auto& e : map) ex += e.x, ey += e.y, tx += by_id[e.id].x, ty += by_id[e.id].y;
  const double n = static_cast<double>(map.size());
  ex /= n, ey /= n, tx /= n, ty /= n;
  double sc = 0, ss = 0;
  for (const auto& e : map) {
    const double ax = e.x - ex, ay = e.y - ey, bx = by_id[e.id].x - tx, by = by_id[e.id].y - ty;
    sc += ax * bx + ay * by;
    ss += ax * by - ay * bx;
  }
  const double th = std::atan2(ss, sc), c = std::cos(th), s = std::sin(th);
  double worst = 0.0;
  for (const auto& e : map) {
    const double x = tx + c * (e.x - ex) - s * (e.y - ey);
    const double y = ty + s * (e.x - ex) + c * (e.y - ey);
    worst = std::max(worst, std::hypot(x - by_id[e.id].x, y - by_id[e.id].y));
  }
  return worst;
}

TEST(BeaconSlam, MapsFourBeaconsOnASimulatedRun) {
  const auto beacons = FourBeacons();
  SimOptions o;
  BeaconSlam slam(Settings());
  testing::Feed(slam, testing::Simulate(beacons, o));
  const auto map = slam.Map();
  ASSERT_EQ(map.size(), 4u);
  for (const auto& e : map) EXPECT_EQ(e.state, BeaconState::kConverged) << e.id;
  EXPECT_LT(MaxError(slam, beacons), 0.5);  // in the start pose's frame
  EXPECT_LT(AlignedMaxError(slam, beacons), 0.2);
  EXPECT_GT(slam.counters().resamplings, 0u);
  EXPECT_EQ(slam.BestPath().size(), slam.PathTimes().size());
  EXPECT_EQ(slam.BestPath().size(), slam.counters().odometry + 1);
}

TEST(BeaconSlam, OdometryAnchoredFrameIsARigidMotionOfTheMap) {
  // [map] anchor_to_odometry moves map and path together: the same run, the same seed, the same
  // beacon-to-beacon distances, and a frame no farther from the truth's (the simulated odometry
  // is good; the start pose is the truth's).
  const auto beacons = FourBeacons();
  const auto run = testing::Simulate(beacons, SimOptions{});
  BeaconSlamSettings on = Settings();
  on.anchor_to_odometry = true;
  BeaconSlam a(Settings()), b(on);
  testing::Feed(a, run);
  testing::Feed(b, run);
  const auto ma = a.Map(), mb = b.Map();
  ASSERT_EQ(ma.size(), 4u);
  ASSERT_EQ(mb.size(), 4u);
  const Pose2 g = b.Gauge();
  EXPECT_GT(std::fabs(g.x) + std::fabs(g.y) + std::fabs(g.theta), 0.0);
  EXPECT_EQ(a.Gauge().x, 0.0);
  for (size_t i = 0; i < 4; ++i) {
    for (size_t j = i + 1; j < 4; ++j) {
      EXPECT_NEAR(std::hypot(ma[i].x - ma[j].x, ma[i].y - ma[j].y),
                  std::hypot(mb[i].x - mb[j].x, mb[i].y - mb[j].y), 1e-9);
    }
  }
  const auto pa = a.BestPath(), pb = b.BestPath();
  ASSERT_EQ(pa.size(), pb.size());
  EXPECT_NEAR(std::hypot(pa[10].x - pa.back().x, pa[10].y - pa.back().y),
              std::hypot(pb[10].x - pb.back().x, pb[10].y - pb.back().y), 1e-9);
  EXPECT_LE(MaxError(b, beacons), MaxError(a, beacons) + 0.02);
}

TEST(BeaconSlam, SameSeedSameResult) {
  const auto run = testing::Simulate(FourBeacons(), SimOptions{});
  BeaconSlam a(Settings(50)), b(Settings(50));
  testing::Feed(a, run);
  testing::Feed(b, run);
  const auto ma = a.Map(), mb = b.Map();
  ASSERT_EQ(ma.size(), mb.size());
  for (size_t i = 0; i < ma.size(); ++i) {
    EXPECT_EQ(ma[i].x, mb[i].x);
    EXPECT_EQ(ma[i].y, mb[i].y);
  }
}

TEST(BeaconSlam, WeightsAndEffectiveSampleSize) {
  BeaconSlamSettings s = Settings(100);
  s.resample_beta = 1e-9;  // never resample: the weights of the last step stay visible
  BeaconSlam slam(s);
  slam.AddKnownBeacon(1, BeaconHypothesis{10.0, 0.0, 1.0, 0.0, 1.0, 0.0});
  for (int i = 0; i < 10; ++i) slam.Odometry(i, 0.2, 0.0, 0.0);
  slam.Ranges(20, {{1, 8.1}});
  const std::vector<double> w = slam.Weights();
  ASSERT_EQ(w.size(), 100u);
  EXPECT_NEAR(std::accumulate(w.begin(), w.end(), 0.0), 1.0, 1e-12);
  double sum2 = 0.0;
  for (double x : w) sum2 += x * x;
  EXPECT_NEAR(slam.LastEss(), 1.0 / (100 * sum2), 1e-9);  // MRPT's ESS(), normalised (eq. 8)
  EXPECT_LT(slam.LastEss(), 1.0);
  EXPECT_GT(*std::max_element(w.begin(), w.end()), *std::min_element(w.begin(), w.end()));
  EXPECT_EQ(slam.counters().resamplings, 0u);
}

TEST(BeaconSlam, ResamplesBelowBetaAndResetsWeights) {
  BeaconSlamSettings s = Settings(100);
  s.resample_beta = 0.999;
  s.motion.sigma_xy_per_m = 0.2;
  BeaconSlam slam(s);
  slam.AddKnownBeacon(1, BeaconHypothesis{10.0, 0.0, 1e-4, 0.0, 1e-4, 0.0});
  for (int i = 0; i < 20; ++i) slam.Odometry(i, 0.2, 0.0, 0.0);  // the particles spread
  slam.Ranges(20, {{1, 6.0}});  // the particles' predictions differ: N_eff drops
  EXPECT_LT(slam.LastEss(), 0.999);
  EXPECT_EQ(slam.counters().resamplings, 1u);
  for (double x : slam.Weights()) EXPECT_NEAR(x, 0.01, 1e-12);
}

TEST(SystematicResampling, CopiesFollowTheWeights) {
  // MRPT's prSystematic, as the filter uses it: particle i is copied floor or ceil of N w_i times.
  const std::vector<double> w = {0.3, 0.25, 0.15, 0.1, 0.05, 0.05, 0.04, 0.03, 0.02, 0.01};
  std::vector<double> log_w;
  for (double x : w) log_w.push_back(std::log(x) + 3.0);  // log weights need no normalising
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    mrpt::random::getRandomGenerator().randomize(seed);
    std::vector<size_t> idx;
    mrpt::bayes::CParticleFilterCapable::computeResampling(
        mrpt::bayes::CParticleFilter::prSystematic, log_w, idx);
    ASSERT_EQ(idx.size(), w.size());
    std::vector<int> count(w.size(), 0);
    for (size_t i : idx) ++count[i];
    for (size_t i = 0; i < w.size(); ++i) {
      EXPECT_GE(count[i], static_cast<int>(std::floor(10 * w[i] + 1e-9))) << i;
      EXPECT_LE(count[i], static_cast<int>(std::ceil(10 * w[i] - 1e-9))) << i;
    }
  }
}

TEST(BeaconSlam, ParticlesShareTheirMapsAfterResampling) {
  std::vector<SimBeacon> many;
  for (int i = 0; i < 500; ++i) many.push_back({i * 7 + 1, (i % 25) * 3.0, (i / 25) * 3.0});
  BeaconSlamSettings s = Settings(100);
  BeaconSlam slam(s);
  for (const auto& b : many) slam.AddKnownBeacon(b.id, {b.x, b.y, 0.01, 0.0, 0.01, 0.0});
  EXPECT_EQ(slam.SharedNodes().leaves, 125u);  // one map (500 / 4 leaves) for all 100 particles
  SimOptions o;
  o.laps = 1;
  testing::Feed(slam, testing::Simulate(many, o));
  const Store::Counts shared = slam.SharedNodes();
  // Without sharing: 100 particles x (125 leaves + 5 inner) map nodes, plus 100 full paths.
  const size_t unshared = 100 * (125 + 5) + 100 * (slam.BestPath().size() / 32 + 1);
  EXPECT_LT(shared.Nodes() * 4, unshared);
  EXPECT_GE(slam.counters().resamplings, 5u);
}

TEST(BeaconSlam, StraightApproachIsAmbiguousUntilTheTurn) {
  BeaconSlamSettings s = Settings(200);
  BeaconSlam slam(s);
  const int32_t id = 42;
  const double bx = 8.0, by = -5.0;
  auto range_from = [&](double x, double y) { return std::hypot(bx - x, by - y); };
  double x = 0.0, y = 0.0;
  for (int i = 0; i < 40; ++i) {  // 8 m straight along x
    slam.Odometry(i, 0.2, 0.0, 0.0);
    x += 0.2;
    slam.Ranges(i, {{id, range_from(x, y)}});
  }
  ASSERT_EQ(slam.Map().size(), 1u);
  EXPECT_EQ(slam.Map()[0].state, BeaconState::kAmbiguous);
  EXPECT_GT(slam.Map()[0].minority_share, 0.2);
  slam.Odometry(100, 0.0, 0.0, M_PI / 4);  // turn left, drive 6 m along y
  slam.Odometry(101, 0.0, 0.0, M_PI / 4);
  for (int i = 0; i < 30; ++i) {
    slam.Odometry(102 + i, 0.2, 0.0, 0.0);
    y += 0.2;
    slam.Ranges(102 + i, {{id, range_from(x, y)}});
  }
  const BeaconEstimate e = slam.Map()[0];
  EXPECT_NE(e.state, BeaconState::kAmbiguous);
  EXPECT_LT(e.minority_share, 0.05);
  EXPECT_NEAR(e.x, bx, 0.3);
  EXPECT_NEAR(e.y, by, 0.3);
}

// Twelve beacons on both sides of a straight 24 m lane, each ranged only within 16 m, so all are
// initialised with two mirror images, and those near the lane's start are out of range when the
// path turns. Drawing the image per particle and letting the weights decide leaves some beacons on
// their mirror images (2^12 combinations for 100 particles, and resampling at the turn fixes the
// out-of-range ones at random); the odometry-frame samples decide each beacon instead.
TEST(BeaconSlam, ManyMirrorAmbiguitiesAreAllDecidedAfterTheTurn) {
  std::vector<SimBeacon> beacons;
  for (int k = 0; k < 12; ++k) {
    const double y = (k % 2 == 0 ? 1.0 : -1.0) * (3.0 + 0.5 * k);
    beacons.push_back(SimBeacon{k, 2.0 * k, y});
  }
  BeaconSlam slam(Settings(100));
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.05);
  double x = 0.0, y = 0.0, theta = 0.0;
  int64_t t = 0;
  auto ranges = [&] {
    std::vector<RangeReading> r;
    for (const SimBeacon& b : beacons) {
      const double d = std::hypot(b.x - x, b.y - y);
      if (d < 16.0) r.push_back({b.id, d + noise(rng)});
    }
    slam.Ranges(++t, r);
  };
  auto drive = [&](int steps) {  // 0.2 m per step along the heading
    for (int i = 0; i < steps; ++i) {
      slam.Odometry(++t, 0.2, 0.0, 0.0);
      x += 0.2 * std::cos(theta), y += 0.2 * std::sin(theta);
      ranges();
    }
  };
  auto turn = [&](double angle) {  // in 0.1 rad steps
    const int n = static_cast<int>(std::lround(std::fabs(angle) / 0.1));
    for (int i = 0; i < n; ++i) slam.Odometry(++t, 0.0, 0.0, angle / n);
    theta += angle;
  };
  drive(120);  // x: 0 -> 24
  turn(M_PI / 2);
  drive(40);  // y: 0 -> 8
  turn(M_PI / 2);
  drive(120);  // back along y = 8
  const auto map = slam.Map();
  ASSERT_EQ(map.size(), beacons.size());
  for (const auto& e : map) {
    EXPECT_NE(e.state, BeaconState::kGathering) << e.id;
    EXPECT_NE(e.state, BeaconState::kAmbiguous) << e.id;
    EXPECT_LT(std::hypot(e.x - beacons[e.id].x, e.y - beacons[e.id].y), 0.5) << e.id;
  }
  EXPECT_LT(MaxError(slam, beacons), 0.5);
  EXPECT_GE(slam.counters().mirrors_decided, 1u);
}

TEST(BeaconSlam, BadInputIsCountedAndNeverReachesTheFilter) {
  BeaconSlamSettings s = Settings(20);
  s.new_beacons = false;
  BeaconSlam slam(s);
  slam.AddKnownBeacon(1, BeaconHypothesis{10.0, 0.0, 1.0, 0.0, 1.0, 0.0});
  EXPECT_FALSE(slam.Odometry(1, std::nan(""), 0, 0));
  EXPECT_FALSE(slam.Odometry(2, 0, INFINITY, 0));
  EXPECT_FALSE(slam.Odometry(3, 100.0, 0, 0));  // jump
  EXPECT_TRUE(slam.Odometry(4, 0.1, 0, 0));
  EXPECT_EQ(slam.Ranges(5, {{1, std::nan("")}, {1, -1.0}, {1, 1e6}, {2, 5.0}, {1, 9.9}}), 1);
  // Ranges with no odometry at all, and an empty message, are fine too.
  EXPECT_EQ(slam.Ranges(6, {}), 0);
  const Counters& c = slam.counters();
  EXPECT_EQ(c.nonfinite_odometry, 2u);
  EXPECT_EQ(c.odometry_jump, 1u);
  EXPECT_EQ(c.odometry, 1u);
  EXPECT_EQ(c.nonfinite_range, 1u);
  EXPECT_EQ(c.bad_range, 2u);
  EXPECT_EQ(c.unknown_beacon, 1u);
  EXPECT_EQ(c.ranges, 1u);
  for (double w : slam.Weights()) EXPECT_TRUE(std::isfinite(w));
  const Pose2 p = slam.BestPose();
  EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta));
  BeaconSlamSettings bad = s;
  bad.particles = 0;
  EXPECT_THROW(BeaconSlam{bad}, std::invalid_argument);
}

TEST(BeaconSlam, SeededBeaconsFollowEachParticlesPose) {
  BeaconSlamSettings s = Settings(50);
  BeaconSlam slam(s);
  slam.SetInitialPose(Pose2{1.0, 2.0, M_PI / 2}, 0);
  for (int i = 0; i < 10; ++i) slam.Odometry(i + 1, 0.2, 0.0, 0.0);  // 2 m along +y
  // Odometry frame = map frame at the start: the robot is near (1, 4).
  slam.SeedBeacon(9, BeaconHypothesis{5.0, 4.0, 0.01, 0.0, 0.01, 0.0});
  const auto map = slam.Map();
  ASSERT_EQ(map.size(), 1u);
  EXPECT_NE(map[0].state, BeaconState::kGathering);
  EXPECT_NEAR(map[0].x, 5.0, 0.2);
  EXPECT_NEAR(map[0].y, 4.0, 0.2);
  EXPECT_GT(map[0].sxx, s.init_sigma_floor_m * s.init_sigma_floor_m);  // the floor is added
  EXPECT_EQ(slam.counters().beacons_initialised, 1u);
  EXPECT_THROW(slam.SeedBeacon(10, BeaconHypothesis{NAN, 0.0, 1.0, 0.0, 1.0, 0.0}),
               std::invalid_argument);
}

TEST(BeaconSlam, HeavyTailsSurviveNonLineOfSight) {
  const auto beacons = FourBeacons();
  SimOptions o;
  o.outlier_prob = 0.15;
  o.seed = 9;
  BeaconSlam slam(Settings());
  testing::Feed(slam, testing::Simulate(beacons, o));
  // The map's shape survives the outliers: over filter seeds 1-20 the error after the rigid fit
  // is 0.011-0.025 m. In the start pose's frame it is 0.12-1.02 m (a rotation about the start is
  // not observable from ranges), so that frame is bounded loosely only.
  EXPECT_LT(AlignedMaxError(slam, beacons), 0.05);
  EXPECT_LT(MaxError(slam, beacons), 1.2);
  EXPECT_GT(slam.counters().outliers, 0u);
}

// The x, y and heading spread of the particles after `steps` straight 0.2 m steps (no ranges:
// equal weights), each with `covariance` (all zero: not given). PoseCovariance() is about the
// best particle (here the first), which adds its own offset from the mean: averaged over seeds
// 1-5, it is about twice the spread's variance.
std::array<double, 3> SpreadAfterSteps(const BeaconSlamSettings& s,
                                       const std::array<double, 9>& covariance, int steps,
                                       Counters* counters = nullptr) {
  std::array<double, 3> sum{};
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    BeaconSlamSettings si = s;
    si.seed = seed;
    BeaconSlam slam(si);
    for (int k = 1; k <= steps; ++k) EXPECT_TRUE(slam.Odometry(k, 0.2, 0.0, 0.0, covariance));
    if (counters) *counters = slam.counters();
    const std::array<double, 9> c = slam.PoseCovariance();
    for (int i = 0; i < 3; ++i) sum[i] += c[4 * i] / 5.0;
  }
  return sum;
}

BeaconSlamSettings MotionOnlySettings() {
  BeaconSlamSettings s = Settings(200);
  s.heading_bias.prior_sigma_rad_per_m = 0.0;  // the motion noise alone spreads the particles
  s.heading_bias.walk_sigma_rad_per_m = 0.0;
  return s;
}

TEST(BeaconSlam, ReportedOdometryCovarianceKeepsTheParticlesSpreadTiny) {
  // 1 mm in x and y and 0.03 mrad in heading per step, as MRPT's RO-SLAM demo log states,
  // against the [motion] model's 6 mm and 0.9 mrad for a 0.2 m step.
  const std::array<double, 9> tiny{1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-9};
  Counters used, model;
  const BeaconSlamSettings s = MotionOnlySettings();
  const auto r = SpreadAfterSteps(s, tiny, 50, &used);
  const auto m = SpreadAfterSteps(s, {}, 50, &model);
  EXPECT_EQ(used.odometry_covariance_used, 50u);
  EXPECT_EQ(used.odometry_covariance_invalid, 0u);
  EXPECT_EQ(model.odometry_covariance_used, 0u);
  // Per step 1e-6 in x and y, 1e-9 in heading; 50 steps, twice that on average (above).
  const double var_xy = 50 * 1e-6, var_th = 50 * 1e-9;
  EXPECT_GT(r[2], var_th);
  EXPECT_LT(r[2], 4.0 * var_th);
  EXPECT_GT(r[0], var_xy);
  EXPECT_LT(r[0], 4.0 * var_xy);
  EXPECT_LT(r[1], 4.0 * var_xy);  // across the path the heading adds about 3 %
  // The model spreads them far more: 36x the variance in x, 800x in heading.
  EXPECT_GT(m[0], 5.0 * r[0]);
  EXPECT_GT(m[1], 5.0 * r[1]);
  EXPECT_GT(m[2], 100.0 * r[2]);

  // Off, or a covariance all zero: the model, draw for draw.
  BeaconSlamSettings off = s;
  off.motion.use_reported_covariance = false;
  const auto o = SpreadAfterSteps(off, tiny, 50, &used);
  EXPECT_EQ(used.odometry_covariance_used, 0u);
  EXPECT_EQ(o, m);

  // The floor adds (scale x the model's sigmas)^2: scale 1 gives the model's spread plus the
  // covariance's.
  BeaconSlamSettings floor = s;
  floor.motion.reported_floor_scale = 1.0;
  const auto f = SpreadAfterSteps(floor, tiny, 50);
  EXPECT_GT(f[0], 0.5 * m[0]);
  EXPECT_GT(f[2], 0.5 * m[2]);
}

TEST(BeaconSlam, InvalidReportedCovarianceIsCountedAndTheModelUsed) {
  const BeaconSlamSettings s = MotionOnlySettings();
  BeaconSlam reference(s);
  BeaconSlam slam(s);
  const double nan = std::nan("");
  const std::vector<std::array<double, 9>> invalid = {
      {nan, 0, 0, 0, 1e-6, 0, 0, 0, 1e-9},         // not finite
      {1e-6, 0, 0, 0, INFINITY, 0, 0, 0, 1e-9},    // not finite
      {1e-6, 5e-7, 0, 0, 1e-6, 0, 0, 0, 1e-9},     // not symmetric
      {-1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-9},       // a negative variance
      {1e-6, 2e-6, 0, 2e-6, 1e-6, 0, 0, 0, 1e-9},  // correlation > 1: not semi-definite
      {0, 1e-6, 0, 1e-6, 0, 0, 0, 0, 0},           // zero variances, non-zero covariance
  };
  int64_t t = 0;
  for (const auto& c : invalid) {
    ++t;
    EXPECT_TRUE(slam.Odometry(t, 0.2, 0.01, 0.05, c));  // the increment is still used
    EXPECT_TRUE(reference.Odometry(t, 0.2, 0.01, 0.05));
  }
  EXPECT_EQ(slam.counters().odometry_covariance_invalid, invalid.size());
  EXPECT_EQ(slam.counters().odometry_covariance_used, 0u);
  EXPECT_EQ(slam.counters().odometry, invalid.size());
  // The [motion] model was used: the same draws as without a covariance.
  const auto a = slam.BestPath(), b = reference.BestPath();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].x, b[i].x);
    EXPECT_EQ(a[i].y, b[i].y);
    EXPECT_EQ(a[i].theta, b[i].theta);
  }
  EXPECT_EQ(slam.PoseCovariance(), reference.PoseCovariance());
  // A rejected increment does not look at its covariance.
  EXPECT_FALSE(slam.Odometry(++t, 100.0, 0, 0, invalid[0]));
  EXPECT_EQ(slam.counters().odometry_covariance_invalid, invalid.size());
}

TEST(ReportedCovariance, FactorsDefiniteAndSemiDefiniteCovariances) {
  // MRPT's Gaussian odometry model: correlated; and one with no heading noise (semi-definite).
  const std::vector<std::array<double, 9>> good = {
      {1.2e-6, 3e-7, -1e-8, 3e-7, 1.1e-6, 1e-8, -1e-8, 1e-8, 1.5e-9},
      {1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 0},
      {1e-6, 1e-6, 0, 1e-6, 1e-6, 0, 0, 0, 1e-9},  // x and y fully correlated
  };
  for (const auto& c : good) {
    const ReportedCovariance r = CheckReportedCovariance(c);
    ASSERT_TRUE(r.given && r.valid);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        double llt = 0;
        for (int k = 0; k < 3; ++k) llt += r.lower[3 * i + k] * r.lower[3 * j + k];
        EXPECT_NEAR(llt, c[3 * i + j], 1e-15) << i << j;
        if (j > i) {
          EXPECT_EQ(r.lower[3 * i + j], 0.0);
        }
      }
    }
  }
  const ReportedCovariance none = CheckReportedCovariance({});
  EXPECT_FALSE(none.given);
  EXPECT_FALSE(none.valid);
}

}  // namespace
}  // namespace civnav::beacons
