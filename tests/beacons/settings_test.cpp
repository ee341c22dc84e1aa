#include "civnav/beacons/settings.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace civnav::beacons {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    const Config c = Config::FromString(text, "b.ini");
    LoadBeaconSlamSettings(c);
    c.CheckAllUsed();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(BeaconSlamSettings, ShippedFileHoldsTheDefaults) {
  const Config c = Config::FromFile(std::string(CIVNAV_SOURCE_DIR) + "/config/beacon_slam.ini");
  const BeaconSlamSettings s = LoadBeaconSlamSettings(c);
  EXPECT_NO_THROW(c.CheckAllUsed());
  const BeaconSlamSettings d;
  std::string error;
  EXPECT_TRUE(s.IsValid(&error)) << error;
  EXPECT_EQ(s.particles, d.particles);
  EXPECT_EQ(s.seed, d.seed);
  EXPECT_EQ(s.resample_beta, d.resample_beta);
  EXPECT_EQ(s.range.sigma_m, d.range.sigma_m);
  EXPECT_EQ(s.range.outlier_prob, d.range.outlier_prob);
  EXPECT_EQ(s.range.max_range_m, d.range.max_range_m);
  EXPECT_EQ(s.motion.sigma_xy_per_m, d.motion.sigma_xy_per_m);
  EXPECT_EQ(s.motion.max_step_rad, d.motion.max_step_rad);
  EXPECT_EQ(s.motion.use_reported_covariance, d.motion.use_reported_covariance);
  EXPECT_EQ(s.motion.reported_floor_scale, d.motion.reported_floor_scale);
  EXPECT_EQ(s.heading_bias.prior_sigma_rad_per_m, d.heading_bias.prior_sigma_rad_per_m);
  EXPECT_EQ(s.calibration.enabled, d.calibration.enabled);
  EXPECT_EQ(s.calibration.bias_prior_sigma_m, d.calibration.bias_prior_sigma_m);
  EXPECT_EQ(s.init.min_samples, d.init.min_samples);
  EXPECT_EQ(s.init_max_samples, d.init_max_samples);
  EXPECT_EQ(s.init.min_baseline_m, d.init.min_baseline_m);
  EXPECT_EQ(s.init.max_outlier_fraction, d.init.max_outlier_fraction);
  EXPECT_EQ(s.init_sigma_floor_m, d.init_sigma_floor_m);
  EXPECT_EQ(s.converged_sigma_m, d.converged_sigma_m);
}

TEST(BeaconSlamSettings, ValuesAreReadAndPassedOn) {
  const Config c = Config::FromString(
      "[particles]\ncount = 7\nseed = 9\n[range]\ndz_m = 1.5\nsigma_m = 0.3\n"
      "[calibration]\nmode = none\n[init]\nmin_samples = 5\nmax_samples = 5\n");
  const BeaconSlamSettings s = LoadBeaconSlamSettings(c);
  EXPECT_EQ(s.particles, 7);
  EXPECT_EQ(s.seed, 9u);
  EXPECT_EQ(s.range.dz_m, 1.5);
  EXPECT_EQ(s.init.dz_m, 1.5);     // trilateration uses the range model's geometry
  EXPECT_EQ(s.init.sigma_m, 0.3);  // and noise
  EXPECT_FALSE(s.calibration.enabled);
  EXPECT_EQ(s.init.min_samples, 5);
}

TEST(BeaconSlamSettings, ReportedCovarianceKeys) {
  const BeaconSlamSettings d;  // on, no floor, by default
  EXPECT_TRUE(d.motion.use_reported_covariance);
  EXPECT_EQ(d.motion.reported_floor_scale, 0.0);
  const BeaconSlamSettings s = LoadBeaconSlamSettings(Config::FromString(
      "[motion]\nuse_reported_covariance = false\nreported_floor_scale = 0.25\n"));
  EXPECT_FALSE(s.motion.use_reported_covariance);
  EXPECT_EQ(s.motion.reported_floor_scale, 0.25);
  EXPECT_NE(ErrorOf("[motion]\nreported_floor_scale = -1\n").find("reported_floor_scale"),
            std::string::npos);
  BeaconSlamSettings bad;
  bad.motion.reported_floor_scale = std::nan("");
  std::string error;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_NE(error.find("reported_floor_scale"), std::string::npos) << error;
}

TEST(BeaconSlamSettings, NoiseEstimateAndOutputFrameKeys) {
  const Config c = Config::FromString(
      "[range]\nestimate_sigma = true\nsigma_prior_ranges = 9\nsigma_memory_ranges = 50\n"
      "sigma_min_m = 0.02\nsigma_max_m = 1.5\n[map]\nanchor_to_odometry = true\n");
  const BeaconSlamSettings s = LoadBeaconSlamSettings(c);
  EXPECT_TRUE(s.noise.estimate);
  EXPECT_EQ(s.noise.prior_ranges, 9.0);
  EXPECT_EQ(s.noise.memory_ranges, 50.0);
  EXPECT_EQ(s.noise.min_sigma_m, 0.02);
  EXPECT_EQ(s.noise.max_sigma_m, 1.5);
  EXPECT_TRUE(s.anchor_to_odometry);
  const BeaconSlamSettings d;  // both off by default
  EXPECT_FALSE(d.noise.estimate);
  EXPECT_FALSE(d.anchor_to_odometry);
  EXPECT_EQ(ErrorOf("[range]\nsigma_min_m = 0.5\nsigma_max_m = 0.1\n")
                .rfind("b.ini: [range] sigma_max_m:", 0),
            0u);
  BeaconSlamSettings bad;
  bad.noise.memory_ranges = 0.5;
  std::string error;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_NE(error.find("noise.memory_ranges"), std::string::npos);
}

TEST(BeaconSlamSettings, MistakesNameFileSectionAndKey) {
  EXPECT_EQ(ErrorOf("[particles]\ncount = 0\n").rfind("b.ini: [particles] count:", 0), 0u);
  EXPECT_EQ(ErrorOf("[range]\nsigma_m = -1\n").rfind("b.ini: [range] sigma_m:", 0), 0u);
  EXPECT_EQ(ErrorOf("[range]\noutlier_prob = 1\n").rfind("b.ini: [range] outlier_prob:", 0), 0u);
  EXPECT_EQ(ErrorOf("[calibration]\nmode = per_beacon\n").rfind("b.ini: [calibration] mode:", 0),
            0u);
  EXPECT_EQ(
      ErrorOf("[init]\nmin_samples = 10\nmax_samples = 9\n").rfind("b.ini: [init] max_samples:", 0),
      0u);
  EXPECT_NE(ErrorOf("[range]\nsigma_mm = 1\n").find("[range] sigma_mm: unknown key"),
            std::string::npos);
  EXPECT_EQ(ErrorOf("[range]\nsigma_m = 0.2\n"), "");
}

}  // namespace
}  // namespace civnav::beacons
