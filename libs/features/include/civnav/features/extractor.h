// Corners and line segments from one range profile: breakpoints, split-and-merge with a threshold
// proportional to each point's noise, weighted TLS lines, corners at line intersections and at
// occluding edges (docs/corners.md).
//
//   1. Breakpoints (Borges & Aldon's adaptive breakpoint detector) between consecutive valid points
//      p_{n-1}, p_n, ranges and ray angles taken from the noise model's origin o:
//        D_max = |p_{n-1} - o| sin(dphi) / sin(lambda - dphi) + k_sigma sqrt(s_{n-1}^2 + s_n^2)
//      with dphi the angle between the two rays and s the points' sigma(k) (sigma_px r(k) for
//      structured light, the lidar range noise for lidar); a jump |p_n - p_{n-1}| > D_max, or
//      dphi >= lambda, is a breakpoint. Its near side is the point closer to o.
//   2. Iterative end-point fit on each run: split at the point k of largest |d_k| / tau(k) when
//      that exceeds 1, d_k the distance to the chord, tau(k) = max(c sigma(k), tau_floor) (c = 0
//      gives the fixed-threshold baseline). Pieces share their split point while splitting; each
//      final piece is fitted without the split points at its inner ends. Pieces with fewer than
//      min_segment_points points are dropped.
//   3. Merge: adjacent pieces of a run whose lines pass the same-line test
//      SameLineChi2 < ChiSquareQuantile(merge_probability, 2) are merged (most similar pair
//      first) and refitted, until no pair passes.
//   3b. Boundary refinement: each boundary between adjacent segments moves, within
//      refine_window points, to where the whitened squared distances of the points to their two
//      lines (as fitted before refinement) are least; each moved segment is refitted once.
//   4. Corners: adjacent segments of a run whose lines meet at an acute angle above
//      min_corner_angle_rad, both at least min_arm_length_m long, and whose intersection lies
//      within max_corner_gap_m of both adjacent segment ends: position = intersection.
//      Occlusion: at a breakpoint, the near side's end point is a one-line corner when its
//      segment ends there and is long enough; the far side's angle is a wildcard. The far side of
//      a jump is not a corner.
// Corner angles: theta from +x_p towards +z_p (atan2(z, x)) of each line leaving the corner,
// pointing away from it; theta1 is the lower-column side. The corner covariance is 4x4 in the
// order (x, z, theta1, theta2); a wildcard angle is 0 and its rows and columns are 0.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "civnav/features/line.h"
#include "civnav/features/noise.h"

namespace civnav::features {

struct ExtractorOptions {
  double breakpoint_lambda_rad = 10.0 * M_PI / 180.0;  ///< (0, pi/2)
  double breakpoint_sigma_factor = 3.0;                ///< k_sigma, >= 0
  double split_c = 5.0;        ///< c of tau(k) = max(c sigma(k), tau_floor); >= 0
  double split_floor_m = 0.0;  ///< tau_floor, >= 0; c and the floor may not both be 0
  int min_segment_points = 5;  ///< >= 2
  /// A piece with fewer points (but at least 3) is kept when its chord is at least this long
  /// (metres; an arm seen at a slant has few points); 0: off.
  double min_segment_length_m = 0;
  double merge_probability = 0.999;  ///< in (0, 1), or 0: no merging
  int fit_iterations = 0;            ///< TLS reweightings before Gauss-Newton, in [0, 100]
  int refine_window = 10;            ///< boundary refinement: points each side, >= 0 (0: none)
  double min_corner_angle_rad = 30.0 * M_PI / 180.0;  ///< (0, pi/2)
  double min_arm_length_m = 0.05;                     ///< >= 0
  double max_corner_gap_m = 0.2;                      ///< > 0
  bool occlusion_corners = true;
  /// Consecutive valid points more than this many columns apart (a run of columns without a
  /// return between them) are a breakpoint whatever their positions: the surface between is not
  /// seen. 0: off (only the geometric rule).
  int break_column_gap = 0;
  /// An occlusion corner needs its far side farther than the near side by more than this many
  /// sigma of the range difference (sqrt(sigma_near^2 + sigma_far^2)); 0: any farther side.
  double occlusion_jump_sigma = 0;
  /// No occlusion corner whose visible line meets the ray to the corner at less than this
  /// (radians; a wall seen at grazing incidence, cut into pieces by the breakpoint rule, is no
  /// occluding edge); 0: off.
  double occlusion_min_incidence_rad = 0;
  /// Drop a piece shorter than min_arm_length_m between two pieces of its run (within
  /// refine_window points of both) before the boundary refinement, which then shares its points
  /// between the two.
  bool drop_short_inner_pieces = false;

  bool IsValid(std::string* error) const;
};

struct Breakpoint {
  int before = 0;           ///< profile index of the last point before the jump
  int after = 0;            ///< profile index of the first point after it
  bool near_before = true;  ///< the near side is `before` (else `after`)
};

struct Segment {
  int first = 0, last = 0;  ///< profile indices of the first and last point fitted
  int points = 0;           ///< points fitted
  Line line;                ///< (alpha, rho) and its covariance
  Eigen::Vector2d start = Eigen::Vector2d::Zero();  ///< first point projected on the line
  Eigen::Vector2d end = Eigen::Vector2d::Zero();    ///< last point projected on the line
  double Length() const { return (end - start).norm(); }
};

struct Corner {
  enum Kind { kIntersection, kOcclusion };
  Kind kind = kIntersection;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  ///< (x_p, z_p)
  double theta1_rad = 0, theta2_rad = 0;               ///< 0 where wildcard
  bool wild1 = false, wild2 = false;
  Eigen::Matrix4d covariance = Eigen::Matrix4d::Zero();  ///< (x, z, theta1, theta2)
  int segment1 = -1, segment2 = -1;  ///< indices into Features::segments, -1 for a wildcard
};

/// Why a profile gave no features.
enum class SkipReason {
  kNone = 0,         ///< processed (it may still have no corners)
  kUnsortedColumns,  ///< columns not strictly increasing
  kNonFinite,        ///< a valid point with a NaN/infinite coordinate, or (structured light) a
                     ///< resolution that is not finite and > 0
  kAllInvalid,       ///< points, none valid
  kTooFewPoints,     ///< fewer valid points than min_segment_points (an empty profile too)
};
const char* ToString(SkipReason r);

struct Features {
  SkipReason skipped = SkipReason::kNone;
  std::vector<Breakpoint> breakpoints;
  std::vector<Segment> segments;  ///< in column order
  std::vector<Corner> corners;    ///< in column order
};

/// Counts over every profile an Extractor saw.
struct ExtractorSummary {
  int64_t profiles = 0, processed = 0;
  int64_t unsorted_columns = 0, non_finite = 0, all_invalid = 0, too_few_points = 0;
  int64_t breakpoints = 0, segments = 0, corners = 0, occlusion_corners = 0;
  int64_t degenerate = 0;  ///< segments and corners dropped as non-finite (coincident points)
  int64_t Skipped() const { return unsorted_columns + non_finite + all_invalid + too_few_points; }
  std::string BriefReport() const;
};

/// Extracts line segments and corners from range profiles with one noise model and one set of
/// options; keeps counts over every profile it was given. Not thread-safe (the summary).
class Extractor {
 public:
  /// Throws std::invalid_argument when the options or the noise model are invalid.
  Extractor(const ExtractorOptions& options, const NoiseModel& noise);

  /// Features of one profile (points in column order). A profile that cannot be processed gives
  /// empty features with `skipped` saying why, and is counted.
  Features Extract(const std::vector<ProfilePoint>& profile);

  const ExtractorSummary& summary() const { return summary_; }
  const ExtractorOptions& options() const { return options_; }
  const NoiseModel& noise() const { return noise_; }

 private:
  struct Scratch;
  /// Why `profile` cannot be processed (kNone: it can); fills the scratch's idx, x, z, res and
  /// column with its valid points' indices, coordinates, r(k) and columns.
  SkipReason Check(const std::vector<ProfilePoint>& profile, Scratch* s) const;

  ExtractorOptions options_;
  NoiseModel noise_;
  double merge_threshold_ = 0;
  ExtractorSummary summary_;
  // Per-point buffers of Extract, kept between calls (no allocation per profile once warm); the
  // valid points' values in structure-of-arrays form (the per-point loops vectorise).
  struct Scratch {
    std::vector<int> idx;
    std::vector<Eigen::Vector2d> pos;
    std::vector<double> x, z, res, column, cxx, cxz, czz;
    std::vector<double> sigma, inv_tau, range, weight, ratio, jump;
  };
  Scratch scratch_;
};

}  // namespace civnav::features
