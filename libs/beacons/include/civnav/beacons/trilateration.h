// Initial position of a beacon from ranges gathered while the robot moves (odometry frame).
//
// A nonlinear least-squares fit of the beacon's (x, y) to the ranges (height difference dz),
// started from both sides of the principal axis of the robot positions: on a straight-line
// approach the two mirror images of the beacon about that line explain the ranges equally, so
// both are returned (kAmbiguous) until the path bends enough for the data to prefer one by more
// than `decide_chi2` (chi-square units). Samples that do not fit (non-line-of-sight) are left out
// one at a time, worst first, up to `max_outlier_fraction`. Too few samples, too short a baseline,
// or a solution whose standard deviation exceeds `max_sigma_m` never initialise a beacon.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace civnav::beacons {

struct RangeSample {
  double x = 0.0, y = 0.0;  ///< robot position (odometry frame)
  double range_m = 0.0;     ///< range, already corrected for any known scale and bias
};

struct TrilaterationOptions {
  double dz_m = 0.0;
  double sigma_m = 0.1;         ///< range noise used for chi-square and covariance
  int min_samples = 6;          ///< at least 3
  double min_baseline_m = 3.0;  ///< extent of the robot positions along their principal axis
  double decide_chi2 = 9.0;     ///< cost gap that picks one mirror image
  double max_rms_sigma = 3.0;   ///< best fit's RMS residual, in sigma_m
  double max_sigma_m = 3.0;     ///< largest standard deviation of an accepted solution
  int max_iterations = 30;
  /// Inconsistent fits drop their worst sample and refit, up to this fraction of the samples.
  double max_outlier_fraction = 0.25;

  bool IsValid(std::string* error) const;
};

struct BeaconHypothesis {
  double x = 0.0, y = 0.0;
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  double chi2 = 0.0;  ///< sum of squared normalised residuals
};

enum class TrilaterationStatus {
  kTooFewSamples,
  kTooLittleBaseline,  ///< includes a solution too uncertain (max_sigma_m)
  kInconsistent,       ///< the best fit leaves residuals above max_rms_sigma
  kAmbiguous,          ///< two mirror hypotheses, both in `hypotheses`
  kUnique,             ///< hypotheses[0]
};
const char* ToString(TrilaterationStatus s);

struct TrilaterationResult {
  TrilaterationStatus status = TrilaterationStatus::kTooFewSamples;
  int count = 0;  ///< hypotheses filled: 0, 1 or 2 (best first)
  std::array<BeaconHypothesis, 2> hypotheses{};
  double baseline_m = 0.0;
  int dropped = 0;  ///< samples left out as outliers
};

TrilaterationResult Trilaterate(const std::vector<RangeSample>& samples,
                                const TrilaterationOptions& options);

}  // namespace civnav::beacons
