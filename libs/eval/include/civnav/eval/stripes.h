// Scoring stripe detections against the simulator's true stripe (docs/stripe.md, "Simulator"):
// the centre error in raw pixels against the Cramer-Rao bound of a pixel-integrated Gaussian,
// the right-region share over the columns that carry a reflection, the profile error against
// r(k), coverage, and the agreement of two detection paths. Knows nothing of LCM or files.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace civnav::eval {

/// The Cramer-Rao bound (standard deviation, px) of the centre c of a stripe whose pixel v holds
/// the integral over [v - 1/2, v + 1/2] of A exp(-(t - c)^2 / (2 s^2)) (plus a background), in
/// white noise of sigma n: sd(c) >= n / sqrt(sum_v (dI_v/dc)^2), with
/// dI_v/dc = A (exp(-(v - 1/2 - c)^2 / (2 s^2)) - exp(-(v + 1/2 - c)^2 / (2 s^2))); the bound's
/// variance averaged over the sub-pixel phase of c (100 phases), its root returned. Amplitude and
/// background unknown do not change it (their Fisher cross terms with c vanish by symmetry, on
/// average over the phase). `noise_sigma` is the whole noise: add 8-bit rounding's 1/12 level^2
/// to the variance first when the image is rounded. Throws std::invalid_argument unless all > 0.
double PixelIntegratedCentreCrb(double amplitude, double sigma_px, double noise_sigma);

/// The truth of one column (absent columns: no single true stripe there).
struct StripeTruth {
  double v_px = 0;          ///< the true raw centre (row)
  double x_m = 0, z_m = 0;  ///< the true profile point
  double resolution_m = 0;  ///< r(k), metres per pixel
  double crb_px = 0;        ///< the bound for this column's stripe (0: not known)
  bool reflection = false;  ///< a secondary reflection in this column
  double reflection_v_px = 0;
};
using StripeTruthFrame = std::vector<std::optional<StripeTruth>>;  ///< indexed by raw column

/// A detected point: its raw sub-pixel position and profile point.
struct StripeDetection {
  double u_px = 0, v_px = 0, x_m = 0, z_m = 0;
};

struct StripeOptions {
  double same_region_px = 2;  ///< a detection within this of the truth is in the right region
  /// r(k) bin edges, metres per pixel (the last bin open).
  std::vector<double> resolution_edges_m = {0, 0.002, 0.005, 0.01, 0.02, 0.05};
};

/// Per r(k) bin: the profile error (in-plane distance between the detected and the true point at
/// the detection's column) of the right-region detections.
struct ResolutionBin {
  double lo_m = 0, hi_m = 0;  ///< hi_m infinity for the last
  size_t n = 0;
  double sum2_m2 = 0;       ///< sum of squared profile errors
  double sum2_over_r = 0;   ///< sum of (error / r)^2 (pixels of stripe shift)
  double RmsM() const;      ///< NaN when empty
  double RmsOverR() const;  ///< NaN when empty
};

struct StripeScore {
  size_t frames = 0, columns = 0;  ///< columns: the frames' widths added up
  size_t truth_columns = 0;        ///< columns with a true stripe
  size_t detections = 0;           ///< every detected point
  size_t without_truth = 0;        ///< detections at columns without a true stripe
  size_t right = 0, wrong = 0;     ///< detections within / beyond same_region_px of the truth
  size_t clean = 0;                ///< right detections in columns without a reflection
  double clean_sum2 = 0, clean_crb2 = 0;              ///< their squared errors and squared bounds
  double right_sum2 = 0;                              ///< squared errors of every right detection
  size_t reflection_columns = 0;                      ///< true stripe with a reflection
  size_t reflection_right = 0, reflection_wrong = 0;  ///< among those, by the detection there
  size_t covered = 0;                                 ///< truth columns with a right detection
  std::vector<ResolutionBin> bins;
  double CleanRms() const;          ///< centre RMS (px) over the clean columns
  double CleanCrb() const;          ///< the root mean squared bound over the same columns
  double RightRms() const;          ///< centre RMS over every right detection
  double RightRegionShare() const;  ///< reflection_right / reflection_columns (NaN if none)
  double Coverage() const;          ///< covered / truth_columns
};

/// One detection's comparison with the truth, for tables.
struct StripeMatch {
  int column = -1;         ///< the truth column nearest u_px
  bool has_truth = false;  ///< truth at both columns around u_px (at u_px itself if integer)
  double error_px = 0;     ///< v_px - the truth's v interpolated at u_px
  double profile_error_m = 0, resolution_m = 0;
  bool right = false, reflection = false;
};

class StripeScorer {
 public:
  explicit StripeScorer(StripeOptions o = {});
  /// Scores one frame (truth.size() its columns). Returns one match per detection, in order.
  std::vector<StripeMatch> Add(const StripeTruthFrame& truth,
                               const std::vector<StripeDetection>& detections);
  const StripeScore& score() const { return s_; }

 private:
  StripeOptions o_;
  StripeScore s_;
};

/// Two detection paths on the same frame: each point of `second` (e.g. the reference path,
/// sub-pixel u) against `fast` (one point per integer column) interpolated at its u; `same`
/// pairs within same_region_px enter the RMS, the rest are counted.
struct TwoPathScore {
  size_t same = 0, other = 0, unpaired = 0;  ///< unpaired: no fast point on both sides
  double sum2 = 0;
  double Rms() const;  ///< NaN when no pair
  void Add(const std::vector<StripeDetection>& fast, const std::vector<StripeDetection>& second,
           double same_region_px = 2);
};

}  // namespace civnav::eval
