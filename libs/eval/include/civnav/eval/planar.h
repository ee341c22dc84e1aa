// Scoring planar estimates against ground truth (docs/beacons.md, "Scoring"): beacon maps, robot
// paths and tags. Rigid SE(2) and similarity fits (Umeyama, least squares), error summaries (RMS,
// median, max), the absolute trajectory error with matching by utime and the share of the
// ground truth's time it covers, and the NEES of 2x2 position covariances with its chi-square band.
// Knows nothing of LCM or files.
//
// Range-only data cannot observe a global rotation (and translation) of the map about the start:
// every score is given in the ground-truth frame and after the rigid fit of the estimate onto the
// truth; the similarity fit's scale exposes a range-scale error that the rigid fit cannot absorb.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace civnav::eval {

/// A planar estimate or truth: a beacon (utime unused), a robot pose (id -1) or a tag's position
/// (id = tag). The covariance is of (x, y) in metres squared; NaN when not given.
struct PlanarEstimate {
  int64_t utime = 0;
  int32_t id = 0;
  double x = 0, y = 0, theta = 0;
  double sxx = std::numeric_limits<double>::quiet_NaN();
  double sxy = std::numeric_limits<double>::quiet_NaN();
  double syy = std::numeric_limits<double>::quiet_NaN();
  bool HasCovariance() const;  ///< finite and positive definite
};

struct Point2 {
  double x = 0, y = 0;
};

/// truth ~ scale * R(theta) * estimate + (tx, ty).
struct Fit2D {
  double theta = 0, scale = 1, tx = 0, ty = 0;
  Point2 Apply(const Point2& p) const;
  /// Moves an estimate: position, heading and covariance (scale^2 R C R^T).
  PlanarEstimate Apply(const PlanarEstimate& e) const;
};

/// The least-squares rigid fit (rotation and translation, scale 1) of `estimate` onto `truth`
/// (Umeyama 1991 without scale; pairs by index). One pair: translation only; none: identity.
/// Throws std::invalid_argument when the sizes differ.
Fit2D FitRigid2D(const std::vector<Point2>& estimate, const std::vector<Point2>& truth);

/// The least-squares similarity fit (Umeyama with scale). Fewer than two distinct estimate
/// points: scale 1 (the rigid fit).
Fit2D FitSimilarity2D(const std::vector<Point2>& estimate, const std::vector<Point2>& truth);

/// RMS, mean, median and max of a set of non-negative errors; n = 0: all NaN.
struct ErrorSummary {
  size_t n = 0;
  double rms = std::numeric_limits<double>::quiet_NaN();
  double mean = std::numeric_limits<double>::quiet_NaN();
  double median = std::numeric_limits<double>::quiet_NaN();
  double max = std::numeric_limits<double>::quiet_NaN();
};
ErrorSummary Summarize(std::vector<double> errors);

/// e^T C^-1 e of a 2D error with C = [[sxx, sxy], [sxy, syy]]; NaN when C is not positive definite
/// or not finite.
double Nees2(double ex, double ey, double sxx, double sxy, double syy);

/// The mean of n NEES values of `dof` dof and the two-sided 95% band n * mean ~ chi-square(n dof)
/// (NeesBand, assuming independent samples).
struct NeesSummary {
  size_t n = 0;        ///< samples with a covariance
  size_t skipped = 0;  ///< samples without a usable covariance (not in the mean)
  double mean = std::numeric_limits<double>::quiet_NaN();
  double lo = std::numeric_limits<double>::quiet_NaN(), hi = lo;  ///< the 95% band (n > 0)
  bool InBand() const { return n > 0 && mean >= lo && mean <= hi; }
};
NeesSummary SummarizeNees(const std::vector<double>& nees, int dof = 2);

/// One estimate matched with one truth, its errors in the truth frame and after the fit.
struct Matched {
  PlanarEstimate estimate, truth;
  double error_m = 0;      ///< |estimate - truth| in the truth frame
  double error_fit_m = 0;  ///< after the rigid fit
  double nees = 0;         ///< of error_m's vector with the estimate's covariance (NaN: none)
  double nees_fit = 0;     ///< after the fit, the covariance rotated with it
};

/// Shared by the map, path and tag scores.
struct PlanarScore {
  std::vector<Matched> matched;
  ErrorSummary truth_frame, fitted;  ///< of error_m and error_fit_m
  NeesSummary nees, nees_fitted;     ///< 2 dof
  Fit2D rigid;                       ///< estimate -> truth
  Fit2D similarity;                  ///< its scale exposes a range-scale error
  ErrorSummary similarity_fitted;    ///< errors after the similarity fit
};

/// Beacon map: estimates and truth paired by id. Estimates with a non-finite position count as
/// missing; ids in the estimate but not in the truth are `extra`.
struct MapScore : PlanarScore {
  size_t truth_count = 0;
  std::vector<int32_t> missing, extra;  ///< sorted
};
MapScore ScoreMap(const std::vector<PlanarEstimate>& estimate,
                  const std::vector<PlanarEstimate>& truth);

/// Path (or one tag's track): each truth sample is matched with the estimate nearest to it in
/// utime when within `tolerance_us`; estimates with a non-finite position are left out. Coverage:
/// the share of the truth's time span that the matched samples stand for (each truth sample for
/// half the time to each neighbour; one sample alone: 1 if matched). `fit` (optional) replaces
/// the path's own rigid fit, e.g. the map's for a tag scored on the map.
struct PathScore : PlanarScore {
  size_t truth_count = 0, estimate_count = 0;
  double coverage = std::numeric_limits<double>::quiet_NaN();
  double truth_span_s = 0;
};
PathScore ScorePath(const std::vector<PlanarEstimate>& estimate,
                    const std::vector<PlanarEstimate>& truth, int64_t tolerance_us,
                    const Fit2D* fit = nullptr);

}  // namespace civnav::eval
