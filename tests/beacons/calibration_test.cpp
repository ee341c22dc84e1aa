// Online range calibration and heading bias on simulated biased radios and odometry. The filter
// sees only odometry and ranges (the simulator's truth is used for scoring only).
#include <gtest/gtest.h>

#include <cmath>

#include "beacon_sim.h"
#include "civnav/beacons/slam.h"

namespace civnav::beacons {
namespace {

using testing::SimOptions;

BeaconSlamSettings Settings() {
  BeaconSlamSettings s;
  s.particles = 300;
  s.seed = 5;
  s.range.sigma_m = 0.1;
  return s;
}

TEST(Calibration, EstimatesTheRangeBiasOfBiasedRadios) {
  SimOptions o;
  o.range_bias_m = 0.3;
  o.laps = 4;
  o.seed = 11;
  BeaconSlamSettings s = Settings();
  s.calibration.bias_prior_sigma_m = 0.4;
  for (const bool sampled : {true, false}) {  // mode = sampled (the default) and mode = global
    s.calibration.sampled = sampled;
    BeaconSlam slam(s);
    testing::Feed(slam, testing::Simulate(testing::FourBeacons(), o));
    const RangeCalibration c = slam.MeanCalibration();
    EXPECT_NEAR(c.bias_m, 0.3, 0.1) << (sampled ? "sampled" : "global");
    EXPECT_NEAR(c.scale, 1.0, 0.02) << (sampled ? "sampled" : "global");
  }
  // Without calibration nothing is estimated.
  BeaconSlamSettings off = s;
  off.calibration.enabled = false;
  BeaconSlam plain(off);
  testing::Feed(plain, testing::Simulate(testing::FourBeacons(), o));
  EXPECT_NEAR(plain.MeanCalibration().bias_m, 0.0, 1e-12);
}

TEST(Calibration, EstimatesTheOdometryHeadingBias) {
  SimOptions o;
  o.heading_bias_rad_per_m = 0.002;
  o.laps = 4;
  o.seed = 12;
  BeaconSlamSettings s = Settings();
  s.calibration.enabled = false;
  s.heading_bias.prior_sigma_rad_per_m = 0.003;
  BeaconSlam slam(s);
  testing::Feed(slam, testing::Simulate(testing::FourBeacons(), o));
  EXPECT_NEAR(slam.MeanHeadingBias(), 0.002, 0.0007);
}

}  // namespace
}  // namespace civnav::beacons
