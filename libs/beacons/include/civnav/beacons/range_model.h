// The range measurement of one beacon seen from one robot pose, and its Kalman update.
//
// Model: a radio on the robot at height difference dz from the beacon measures
//   z = scale * sqrt(dx^2 + dy^2 + dz^2) + bias + noise,   (dx, dy) = beacon - robot (map frame),
// with noise ~ N(0, sigma^2) for a line-of-sight reading and, with probability `outlier_prob`, a
// reading spread uniformly over [0, max_range_m] (non-line-of-sight, multipath): a Gaussian +
// uniform mixture, so one wild range cannot wipe out a particle.
//
// The particle's weight factor is the paper's equation 7, w = |2 pi Z|^-1/2 exp(-1/2 nu^T Z^-1 nu)
// with the innovation nu = z - h and its covariance Z = H P H^T + sigma^2, mixed with the uniform
// density; it is returned as a logarithm. The Kalman update is applied only when the reading is
// more likely an inlier than an outlier (posterior inlier probability >= 0.5).
#pragma once

#include <cstddef>
#include <vector>

#include "civnav/beacons/store.h"

namespace civnav::beacons {

struct RangeModel {
  double dz_m = 0.0;           ///< beacon-tag height difference
  double sigma_m = 0.1;        ///< line-of-sight range noise (the estimate's start: RangeNoise)
  double outlier_prob = 0.05;  ///< weight of the uniform component, [0, 1)
  double max_range_m = 100.0;  ///< support of the uniform component
};

/// Range calibration of one particle, z = scale * d + bias, as a Gaussian (scale, bias) estimated
/// with the beacons: each range update is a joint Kalman update of [beacon x, y, scale, bias]
/// from block-diagonal prior covariance, keeping the two diagonal blocks afterwards (the
/// cross-covariance is dropped, as in a decoupled filter; process noise keeps it from freezing).
/// With zero covariance the calibration is a constant.
struct RangeCalibration {
  double scale = 1.0;
  double bias_m = 0.0;
  double s_ss = 0.0, s_sb = 0.0, s_bb = 0.0;  ///< covariance of (scale, bias)
};

/// The predicted range and its Jacobian with respect to the beacon's (x, y).
struct RangePrediction {
  double range_m = 0.0;
  double dh_dx = 0.0, dh_dy = 0.0;
};
RangePrediction PredictRange(const Pose2& robot, double bx, double by, const RangeModel& m,
                             const RangeCalibration& cal);

struct RangeUpdate {
  double log_likelihood = 0.0;  ///< log of the mixture density (eq. 7 mixed with the uniform)
  double inlier_prob = 1.0;     ///< posterior probability of the Gaussian component
  double innovation_m = 0.0;
  double innovation_var = 0.0;  ///< Z
  bool applied = false;         ///< the Kalman update was applied to the beacon
};

/// The mixture's log density of innovation `nu` with Gaussian variance `Z` (eq. 7 mixed with the
/// uniform outlier density of `m`); *inlier_prob the posterior of the Gaussian component.
double RangeLogLikelihood(double nu, double Z, const RangeModel& m, double* inlier_prob);

/// Updates `b` (and `cal`, when its covariance is not zero) in place with range `z_m` from
/// `robot`; returns the weight factor. A non-finite result leaves both unchanged and returns
/// log_likelihood = -inf with applied = false.
RangeUpdate UpdateBeacon(Beacon& b, const Pose2& robot, double z_m, const RangeModel& m,
                         RangeCalibration& cal);

/// Online estimate of the line-of-sight range noise sigma (one for all beacons), robust to
/// outliers: 1.4826 times the median of the last `memory` absolute noise values |eps| (each the
/// noise's share of one range's innovation, from ranges to beacons known better than the noise),
/// clamped to [min_m, max_m]; the prior sigma until `prior_ranges` values are in. A median is not
/// moved by NLOS readings below half of the window, and has no fixed point at a wrong sigma (the
/// mixture's EM, weighting ranges by their inlier probability, locks onto a wide Gaussian when it
/// starts wide among many NLOS ranges: measured in tests/beacons/noise_test.cpp).
class RangeNoise {
 public:
  RangeNoise() = default;
  RangeNoise(double prior_sigma_m, double prior_ranges, double memory, double min_m, double max_m);
  /// One absolute noise value (m); non-finite or negative input is ignored.
  void Add(double abs_noise_m);
  double sigma_m() const { return sigma_; }
  size_t count() const { return window_.size(); }

 private:
  std::vector<double> window_, scratch_;
  size_t next_ = 0, memory_ = 1, prior_ = 1;
  double min_ = 0.0, max_ = 0.0, sigma_ = 0.1;
};

}  // namespace civnav::beacons
