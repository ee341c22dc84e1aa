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

/// The line-of-sight noise's share of one range: E[eps^2 | nu] for the Gaussian component of the
/// innovation nu = eps + (beacon and calibration part), eps ~ N(0, sigma^2), Z = var(nu):
/// sigma^4 nu^2 / Z^2 + sigma^2 - sigma^4 / Z (the E step of EM for a variance component; it is
/// sigma^2 when the beacon is so uncertain that the range says nothing of the noise).
double ExpectedNoiseSquare(double nu, double Z, double sigma_m);

/// Online estimate of the line-of-sight range noise sigma (one for all beacons): stochastic EM
/// with forgetting. Each range adds ExpectedNoiseSquare with the weight of its posterior inlier
/// probability (so outliers, which the uniform component explains, do not inflate it); the
/// estimate is sqrt(sum_e / sum_w) over an exponential window of `memory` weight units, started
/// from `prior_weight` pseudo-ranges at the prior sigma, clamped to [min_m, max_m].
class RangeNoise {
 public:
  RangeNoise() = default;
  RangeNoise(double prior_sigma_m, double prior_weight, double memory, double min_m, double max_m);
  /// One range's E-step value `e2` (m^2) with weight `w` in [0, 1]; non-finite input is ignored.
  void Add(double e2, double w);
  double sigma_m() const { return sigma_; }
  double weight() const { return sum_w_; }  ///< effective number of ranges behind the estimate

 private:
  double sum_e_ = 0.0, sum_w_ = 0.0;
  double forget_ = 1.0, min_ = 0.0, max_ = 0.0, sigma_ = 0.1;
};

}  // namespace civnav::beacons
