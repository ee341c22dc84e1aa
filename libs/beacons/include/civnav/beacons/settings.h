// Settings of range-only FastSLAM (BeaconSlam) and their loader from a strict INI file.
//
// Sections and keys of config/beacon_slam.ini (every key optional; the defaults are below):
//   [particles]   count = 100, seed = 1, resample_beta = 0.5 (resample when N_eff/N < beta: eq. 8)
//   [range]       dz_m = 0, sigma_m = 0.5, outlier_prob = 0.05, max_range_m = 150,
//                 estimate_sigma = false, sigma_prior_ranges = 5, sigma_memory_ranges = 500,
//                 sigma_min_m = 0.01, sigma_max_m = 2
//   [motion]      sigma_xy_per_m = 0.02, sigma_xy_m = 0.002, sigma_theta_per_rad = 0.02,
//                 sigma_theta_per_m = 0.002, sigma_theta_rad = 0.0005, max_step_m = 5,
//                 max_step_rad = 1.5, use_reported_covariance = true, reported_floor_scale = 0
//   [heading_bias] prior_sigma_rad_per_m = 0.0005, walk_sigma_rad_per_m = 0.00002 (per sqrt(m))
//   [calibration] mode = global | none, scale_prior_sigma = 0.03, bias_prior_sigma_m = 0.3,
//                 scale_walk_sigma = 0.0002, bias_walk_sigma_m = 0.002 (per range update)
//   [init]        min_samples = 8, max_samples = 60, min_baseline_m = 3, decide_chi2 = 9,
//                 max_rms_sigma = 3, max_sigma_m = 3, max_outlier_fraction = 0.25,
//                 sigma_floor_m = 0.3
//   [map]         new_beacons = true, converged_sigma_m = 0.5, ambiguous_share = 0.05,
//                 anchor_to_odometry = false
#pragma once

#include <cstdint>
#include <string>

#include "civnav/beacons/range_model.h"
#include "civnav/beacons/trilateration.h"
#include "civnav/core/config.h"

namespace civnav::beacons {

/// Odometry noise per step: sigma_xy = sigma_xy_m + sigma_xy_per_m * |step|, sigma_theta =
/// sigma_theta_rad + sigma_theta_per_rad * |dtheta| + sigma_theta_per_m * |step|.
struct MotionNoise {
  double sigma_xy_per_m = 0.02;
  double sigma_xy_m = 0.002;
  double sigma_theta_per_rad = 0.02;
  double sigma_theta_per_m = 0.002;
  double sigma_theta_rad = 0.0005;
  double max_step_m = 5.0;  ///< a larger increment is rejected as a jump
  double max_step_rad = 1.5;
  /// An increment that comes with a valid covariance (odometry_t.covariance not all zero) is
  /// sampled from that covariance instead of the sigmas above.
  bool use_reported_covariance = true;
  /// With a reported covariance, the sigmas above times this scale are added (as variances, on
  /// the diagonal) to it: a floor for a source that claims too little. 0: the covariance alone.
  double reported_floor_scale = 0.0;
};

/// Heading bias state of each particle: theta += bias * |step|, bias a random walk.
struct HeadingBiasModel {
  double prior_sigma_rad_per_m = 0.0005;
  double walk_sigma_rad_per_m = 0.00002;  ///< per sqrt(metre travelled)
};

/// Online range calibration z = scale * d + bias, one Gaussian (scale, bias) per particle (global
/// to all beacons), updated with every range (range_model.h); walk sigmas are its process noise.
struct CalibrationModel {
  bool enabled = true;  ///< mode = global or sampled; false: mode = none (scale 1, bias 0)
  /// mode = sampled: each particle draws its own constant (scale, bias) from the prior at the
  /// start, jittered by the walk sigmas at every range update, and the particle weights choose
  /// among them (no Kalman update of the calibration); a new beacon's seed is moved along the
  /// ray from the robot to the particle's calibrated range. mode = global: a Gaussian per
  /// particle, updated with each range (range_model.h).
  bool sampled = true;
  double scale_prior_sigma = 0.03;
  double bias_prior_sigma_m = 0.3;
  double scale_walk_sigma = 0.0002;  ///< per range update
  double bias_walk_sigma_m = 0.002;
};

/// Online estimate of the line-of-sight range noise (range_model.h: RangeNoise), started from
/// [range] sigma_m as `prior_ranges` pseudo-ranges. The estimate replaces sigma_m in every
/// range's likelihood and Kalman update, in the trilateration of new beacons (chi-square, RMS
/// gate, covariance), and scales the new beacons' sigma floor (init_sigma_floor_m at sigma_m).
struct RangeNoiseModel {
  bool estimate = false;  ///< true: sigma_m is the estimate's start; false: a constant
  double prior_ranges = 5.0;
  double memory_ranges = 500.0;  ///< exponential window, in ranges
  double min_sigma_m = 0.01;
  double max_sigma_m = 2.0;
};

struct BeaconSlamSettings {
  int particles = 100;
  uint64_t seed = 1;
  double resample_beta = 0.5;
  RangeModel range{0.0, 0.5, 0.05, 150.0};
  RangeNoiseModel noise;
  MotionNoise motion;
  HeadingBiasModel heading_bias;
  CalibrationModel calibration;
  TrilaterationOptions init{0.0, 0.5, 8, 3.0, 9.0, 3.0, 3.0, 30};
  int init_max_samples = 60;  ///< sliding window of gathered ranges per beacon
  /// Added (in quadrature) to a new beacon's sigma, at range noise range.sigma_m; with the noise
  /// estimated it scales with the estimate.
  double init_sigma_floor_m = 0.3;
  bool new_beacons = true;  ///< false: ranges to beacons not in the map are counted, unused
  /// Localization only: beacons added as known (AddKnownBeacon) are never updated; their
  /// covariance still enters each range's innovation variance. Set by the program, not a key.
  bool fixed_beacons = false;
  double converged_sigma_m = 0.5;
  double ambiguous_share = 0.05;
  /// Outputs in the frame fitted to the odometry (BeaconSlam::Gauge()); false: the best
  /// particle's own frame.
  bool anchor_to_odometry = false;

  /// Checks every field; the message names the field, its value and the rule.
  bool IsValid(std::string* error) const;
};

/// Reads the sections above from `c`. Throws ConfigError naming file, section and key.
BeaconSlamSettings LoadBeaconSlamSettings(const Config& c);

}  // namespace civnav::beacons
