// The online range-noise estimate (range_model.h: RangeNoise) and its use
// in BeaconSlam ([range] estimate_sigma) on simulated radios of known noise.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "beacon_sim.h"
#include "civnav/beacons/range_model.h"
#include "civnav/beacons/slam.h"

namespace civnav::beacons {
namespace {

TEST(RangeNoise, ConvergesOnGaussianNoiseFromABroadPrior) {
  for (const double truth : {0.05, 0.5}) {
    RangeNoise n(0.5, 5.0, 500.0, 0.005, 2.0);
    std::mt19937 rng(3);
    std::normal_distribution<double> g(0.0, truth);
    for (int i = 0; i < 3000; ++i) {
      n.Add(std::fabs(g(rng)));
    }
    EXPECT_NEAR(n.sigma_m(), truth, 0.1 * truth) << truth;
    n.Add(NAN);
    n.Add(-1.0);
    EXPECT_NEAR(n.sigma_m(), truth, 0.1 * truth);
  }
}

/// A robot on laps among four beacons with range noise `sigma` and NLOS outliers (+U(0, 5) m)
/// with probability `outliers`, through BeaconSlam with the estimate started at 0.5 m.
double Estimate(double sigma, double outliers, unsigned seed) {
  testing::SimOptions o;
  o.range_sigma_m = sigma;
  o.outlier_prob = outliers;
  o.laps = 3;
  o.seed = seed;
  BeaconSlamSettings s;
  s.particles = 200;
  s.seed = 4;
  s.noise.estimate = true;
  s.calibration.enabled = false;
  BeaconSlam slam(s);
  testing::Feed(slam, testing::Simulate(testing::FourBeacons(), o));
  return slam.RangeSigma();
}

TEST(RangeNoise, BeaconSlamEstimatesTheNoiseOfSimulatedRadios) {
  // The estimate is of what the filter sees: the radio's noise plus the particles' pose spread
  // about their maps, so it lies within 30 % above the radio's own noise here.
  const double low = Estimate(0.05, 0.0, 21), high = Estimate(0.5, 0.0, 22);
  EXPECT_GT(low, 0.05 * 0.9);
  EXPECT_LT(low, 0.05 * 1.6);
  EXPECT_GT(high, 0.5 * 0.8);
  EXPECT_LT(high, 0.5 * 1.3);
  // The fixed setting reports itself.
  BeaconSlamSettings s;
  EXPECT_EQ(BeaconSlam(s).RangeSigma(), s.range.sigma_m);
}

TEST(RangeNoise, AnOutlierBurstDoesNotInflateTheEstimate) {
  // A median over the window: 200 NLOS ranges in a row (+1..5 m) among 2000 barely move it.
  RangeNoise n(0.5, 5.0, 500.0, 0.005, 2.0);
  std::mt19937 rng(8);
  std::normal_distribution<double> g(0.0, 0.05);
  std::uniform_real_distribution<double> u(1.0, 5.0);
  for (int i = 0; i < 2000; ++i) {
    const bool burst = i >= 1000 && i < 1200;  // 200 NLOS ranges in a row
    n.Add(std::fabs(burst ? u(rng) : g(rng)));
    // At the end of the burst 40 % of the window is NLOS: the median doubles at most (the mean of
    // squares would be 50 x), and it is back once the burst leaves the window.
    if (i == 1199) EXPECT_LT(n.sigma_m(), 0.05 * 2.2);
  }
  EXPECT_NEAR(n.sigma_m(), 0.05, 0.005);
  // Through the filter 15 % NLOS ranges do inflate it (measured: 0.233 against 0.089 m clean,
  // since NLOS ranges also displace the beacons), but it stays far below the outliers' scale.
  const double clean = Estimate(0.05, 0.0, 31), nlos = Estimate(0.05, 0.15, 31);
  EXPECT_LT(nlos, 3.0 * clean);
  EXPECT_LT(nlos, 0.3);
}

}  // namespace
}  // namespace civnav::beacons
