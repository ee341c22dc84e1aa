// Scoring corner lists against ground-truth corners (docs/corners.md, "civnav-eval"): one-to-one
// matching within a radius max(min_radius, sigma_factor * sigma) of each detection, within a
// range cap; precision, recall, position and angle errors, wildcard correctness, and the same by
// range band. Knows nothing of LCM or files.
//
// Corners are in the profile frame, the sensor at the origin; range = |(x, z)|.
#pragma once

#include <cstddef>
#include <limits>
#include <vector>

namespace civnav::eval {

struct EvalCorner {
  double x_m = 0, z_m = 0, theta1_rad = 0, theta2_rad = 0;
  bool wild1 = false, wild2 = false;
  /// Position sigma of a detection (the square root of its covariance's largest eigenvalue); 0
  /// for a true corner.
  double sigma_m = 0;
  double Range() const;
};

/// sqrt of the largest eigenvalue of the 2x2 position covariance [[cxx, cxz], [cxz, czz]] (0 if
/// it is not finite or negative).
double PositionSigma(double cxx, double cxz, double czz);

struct MatchOptions {
  double min_radius_m = 0.05;
  double sigma_factor = 2;
  double max_range_m = std::numeric_limits<double>::infinity();  ///< the range cap
  bool IsValid() const;
};

struct CornerMatch {
  size_t truth = 0, detection = 0;
  double distance_m = 0;
};

/// One-to-one matches between the corners within the range cap: a pair qualifies when their
/// distance is at most max(min_radius_m, sigma_factor * detection.sigma_m); pairs are taken
/// closest first (greedy), each corner at most once. Sorted by truth index.
std::vector<CornerMatch> MatchCorners(const std::vector<EvalCorner>& truth,
                                      const std::vector<EvalCorner>& detections,
                                      const MatchOptions& o);

/// |a - b| wrapped to [0, pi].
double AngleError(double a, double b);

struct BandScore {
  double lo_m = 0, hi_m = 0;
  size_t truths = 0, detections = 0;  ///< in the band (truths by their range, detections by theirs)
  size_t matched_truths = 0, matched_detections = 0;
  double Precision() const;  ///< NaN with no detection
  double Recall() const;     ///< NaN with no truth
  double F1() const;         ///< NaN when either is
};

/// Accumulates the matches of many profiles.
class CornerScorer {
 public:
  /// `band_edges`: increasing range band edges (e.g. 0, 1, 3, inf).
  CornerScorer(const MatchOptions& o, std::vector<double> band_edges);

  /// Matches one profile's corners and accumulates; returns the matches. `ignore`: borderline
  /// true corners, neither required nor false: a detection left unmatched within the radius of
  /// one of them is not counted (ignored_detections()).
  std::vector<CornerMatch> Add(const std::vector<EvalCorner>& truth,
                               const std::vector<EvalCorner>& detections,
                               const std::vector<EvalCorner>& ignore = {});
  size_t ignored_detections() const { return ignored_; }

  BandScore Total() const { return total_; }
  const std::vector<BandScore>& bands() const { return bands_; }
  /// Median position error (m) of the matches whose true range is in [lo, hi); NaN if none.
  double MedianPositionError(double lo_m = 0,
                             double hi_m = std::numeric_limits<double>::infinity()) const;
  /// Median and 95th percentile of the angle errors (rad) of the angles visible in both.
  double MedianAngleError() const;
  double AngleErrorQuantile(double q) const;
  size_t angle_samples() const { return angle_errors_.size(); }
  /// Matched true corners with a wildcard (occluded) and how many of those the detection flagged
  /// exactly alike; the same for matched two-line corners (no wildcard in the truth).
  size_t occluded_matched() const { return occluded_matched_; }
  size_t occluded_flags_right() const { return occluded_right_; }
  size_t two_line_matched() const { return two_line_matched_; }
  size_t two_line_flags_right() const { return two_line_right_; }
  /// Occluded true corners within the cap, matched or not.
  size_t occluded_truths() const { return occluded_truths_; }

 private:
  MatchOptions o_;
  std::vector<double> edges_;
  std::vector<BandScore> bands_;
  BandScore total_;
  std::vector<std::pair<double, double>> position_errors_;  // true range, error
  std::vector<double> angle_errors_;
  size_t occluded_matched_ = 0, occluded_right_ = 0, two_line_matched_ = 0, two_line_right_ = 0;
  size_t occluded_truths_ = 0;
  size_t ignored_ = 0;
};

}  // namespace civnav::eval
