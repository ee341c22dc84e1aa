#include "civnav/features/extractor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "civnav/core/chi2.h"

namespace civnav::features {
namespace {

// Each final segment's maximum-likelihood fit from its trial line stops after a Gauss-Newton
// step below this many standard deviations (FitLine's 0.01 took a second pass over the points
// for nearly every segment; docs/corners.md, technique step 4 and "Speed, fourth pass").
constexpr double kFinalFitStopSigma = 0.3;
// A piece of a run: valid-point positions [lo, hi] (indices into the run's valid list).
struct Piece {
  int lo = 0, hi = 0;
  bool moved = false;  ///< its ends moved since its trial line was fitted (boundary refinement)
};

// A line's direction (-sin alpha, cos alpha) from its normal (cos alpha, sin alpha): exactly
// Line::Direction() when `normal` is Line::Normal().
Eigen::Vector2d DirectionOf(const Eigen::Vector2d& normal) { return {-normal.y(), normal.x()}; }

// The direction `t` of a line leaving `corner` towards `towards`, as theta = atan2(z, x).
double LeavingAngle(Eigen::Vector2d t, const Eigen::Vector2d& corner,
                    const Eigen::Vector2d& towards) {
  if (t.dot(towards - corner) < 0) t = -t;
  return std::atan2(t.y(), t.x());
}

// Weighted moments of points about a reference: sums of w, w d, w d d^T (d = p - reference).
struct Moments {
  double w = 0, x = 0, z = 0, xx = 0, xz = 0, zz = 0;
  Moments Plus(double wk, const Eigen::Vector2d& d) const {
    return {w + wk,
            x + wk * d.x(),
            z + wk * d.y(),
            xx + wk * d.x() * d.x(),
            xz + wk * d.x() * d.y(),
            zz + wk * d.y() * d.y()};
  }
  Moments Minus(const Moments& m) const {
    return {w - m.w, x - m.x, z - m.z, xx - m.xx, xz - m.xz, zz - m.zz};
  }
  // The closed-form weighted TLS line and its covariance: with the centroid c, the centred
  // moments M and m_tt = t^T M t along the line, the information of (alpha, rho) is
  // [[m_tt + w (t.c)^2, -w t.c], [-w t.c, w]], so var alpha = 1/m_tt, cov = (t.c)/m_tt,
  // var rho = 1/w + (t.c)^2/m_tt.
  // `normal`, when given, gets the line's Normal() (its cosine and sine, computed here anyway).
  civnav::features::Line Line(const Eigen::Vector2d& reference,
                              Eigen::Vector2d* normal = nullptr) const {
    civnav::features::Line l;
    const double cx = x / w, cz = z / w;
    const double mxx = xx - w * cx * cx, mxz = xz - w * cx * cz, mzz = zz - w * cz * cz;
    l.alpha_rad = 0.5 * std::atan2(-2 * mxz, mzz - mxx);
    const Eigen::Vector2d c = reference + Eigen::Vector2d(cx, cz);
    const double c0 = std::cos(l.alpha_rad), s0 = std::sin(l.alpha_rad);
    l.rho_m = c0 * c.x() + s0 * c.y();
    // alpha is in [-pi/2, pi/2]: Normalise changes it only when rho < 0 (by pi); else the same
    // sine and cosine.
    const bool turned = l.rho_m < 0;
    Normalise(&l.alpha_rad, &l.rho_m);
    double st = s0, ct = c0;  // t = (-st, ct)
    if (turned) {
      st = std::sin(l.alpha_rad);
      ct = std::cos(l.alpha_rad);
    }
    const double mtt = st * st * mxx - 2 * st * ct * mxz + ct * ct * mzz;
    const double tc = -st * c.x() + ct * c.y();
    l.covariance << 1 / mtt, tc / mtt, tc / mtt, 1 / w + tc * tc / mtt;
    if (normal) *normal = {ct, st};
    return l;
  }
};

bool Finite(const Segment& s) {
  return std::isfinite(s.line.alpha_rad) && std::isfinite(s.line.rho_m) &&
         s.line.covariance.allFinite() && s.start.allFinite() && s.end.allFinite();
}

// Per-profile working containers, kept between calls so that a profile allocates nothing once
// they have grown (cleared, not freed; one set per thread).
struct Buffers {
  std::vector<Piece> runs, stack, pieces;
  std::vector<int> cuts;
  std::vector<std::pair<int, int>> run_segments, seg_range;
  std::vector<Moments> prefix;
  std::vector<Segment> segs;
  std::vector<Eigen::Vector2d> normals;  ///< of f.segments (Line::Normal() of each)
  std::vector<double> ca, cb;
};

Buffers& ThreadBuffers() {
  static thread_local Buffers b;
  return b;
}

// Step 1's rules for every pair of consecutive valid points (k - 1, k), k in [1, n): jump[k] = 1
// where it is a breakpoint (the geometric rule, or columns more than column_step apart), else 0
// (see Extract). A loop without branches over
// unaliased arrays of doubles (it vectorises; a byte array would keep it from doing so).
void GeometricJumps(int n, const double* __restrict x, const double* __restrict z,
                    const double* __restrict column, const double* __restrict range,
                    const double* __restrict sigma, double ox, double oz, double sin_lambda,
                    double cos_lambda, double ks, double column_step, double* __restrict jump) {
  for (int k = 1; k < n; ++k) {
    const double ax = x[k - 1] - ox, az = z[k - 1] - oz, bx = x[k] - ox, bz = z[k] - oz;
    const double na = range[k - 1], nb = range[k];
    const bool rays = na > 0 && nb > 0;
    const double cross = std::abs(ax * bz - az * bx);
    const double den = sin_lambda * (ax * bx + az * bz) - cos_lambda * cross;
    const bool wide = rays && den <= 0;  // dphi >= lambda
    const double geometric = rays && !(den <= 0) ? na * cross / den : 0.0;
    const double dx = x[k] - x[k - 1], dz = z[k] - z[k - 1];
    const double step2 = dx * dx + dz * dz;
    // dmax >= geometric >= 0 (rounding is monotone): a step within `geometric` is no jump.
    const double dmax =
        geometric + ks * std::sqrt(sigma[k - 1] * sigma[k - 1] + sigma[k] * sigma[k]);
    const bool gap = column[k] - column[k - 1] > column_step;
    jump[k] = wide || (step2 > geometric * geometric && step2 > dmax * dmax) || gap ? 1.0 : 0.0;
  }
}

}  // namespace

const char* ToString(SkipReason r) {
  switch (r) {
    case SkipReason::kNone:
      return "none";
    case SkipReason::kUnsortedColumns:
      return "unsorted columns";
    case SkipReason::kNonFinite:
      return "non-finite point";
    case SkipReason::kAllInvalid:
      return "all points invalid";
    case SkipReason::kTooFewPoints:
      return "too few points";
  }
  return "unknown";
}

bool ExtractorOptions::IsValid(std::string* error) const {
  std::ostringstream m;
  auto finite_nonneg = [](double v) { return std::isfinite(v) && v >= 0; };
  if (!(breakpoint_lambda_rad > 0 && breakpoint_lambda_rad < M_PI / 2)) {
    m << "ExtractorOptions::breakpoint_lambda_rad = " << breakpoint_lambda_rad
      << ", must be in (0, pi/2)";
  } else if (!finite_nonneg(breakpoint_sigma_factor)) {
    m << "ExtractorOptions::breakpoint_sigma_factor = " << breakpoint_sigma_factor
      << ", must be finite and >= 0";
  } else if (!finite_nonneg(split_c)) {
    m << "ExtractorOptions::split_c = " << split_c << ", must be finite and >= 0";
  } else if (!finite_nonneg(split_floor_m)) {
    m << "ExtractorOptions::split_floor_m = " << split_floor_m << ", must be finite and >= 0";
  } else if (split_c == 0 && split_floor_m == 0) {
    m << "ExtractorOptions::split_c and split_floor_m are both 0 (a zero split threshold)";
  } else if (min_segment_points < 2) {
    m << "ExtractorOptions::min_segment_points = " << min_segment_points << ", must be >= 2";
  } else if (!(merge_probability == 0 || (merge_probability > 0 && merge_probability < 1))) {
    m << "ExtractorOptions::merge_probability = " << merge_probability
      << ", must be in (0, 1) (or 0, which disables merging)";
  } else if (fit_iterations < 0 || fit_iterations > 100) {
    m << "ExtractorOptions::fit_iterations = " << fit_iterations << ", must be in [0, 100]";
  } else if (refine_window < 0) {
    m << "ExtractorOptions::refine_window = " << refine_window << ", must be >= 0";
  } else if (!(min_corner_angle_rad > 0 && min_corner_angle_rad < M_PI / 2)) {
    m << "ExtractorOptions::min_corner_angle_rad = " << min_corner_angle_rad
      << ", must be in (0, pi/2)";
  } else if (!finite_nonneg(min_arm_length_m)) {
    m << "ExtractorOptions::min_arm_length_m = " << min_arm_length_m << ", must be finite and >= 0";
  } else if (!finite_nonneg(min_segment_length_m)) {
    m << "ExtractorOptions::min_segment_length_m = " << min_segment_length_m
      << ", must be finite and >= 0";
  } else if (break_column_gap < 0) {
    m << "ExtractorOptions::break_column_gap = " << break_column_gap << ", must be >= 0";
  } else if (!finite_nonneg(occlusion_jump_sigma)) {
    m << "ExtractorOptions::occlusion_jump_sigma = " << occlusion_jump_sigma
      << ", must be finite and >= 0";
  } else if (!(occlusion_min_incidence_rad >= 0 && occlusion_min_incidence_rad < M_PI / 2)) {
    m << "ExtractorOptions::occlusion_min_incidence_rad = " << occlusion_min_incidence_rad
      << ", must be in [0, pi/2)";
  } else if (!(std::isfinite(max_corner_gap_m) && max_corner_gap_m > 0)) {
    m << "ExtractorOptions::max_corner_gap_m = " << max_corner_gap_m << ", must be finite and > 0";
  } else {
    return true;
  }
  if (error) *error = m.str();
  return false;
}

std::string ExtractorSummary::BriefReport() const {
  std::ostringstream m;
  m << "profiles " << profiles << ", processed " << processed << ", skipped " << Skipped()
    << " (unsorted columns " << unsorted_columns << ", non-finite " << non_finite
    << ", all invalid " << all_invalid << ", too few points " << too_few_points << "); breakpoints "
    << breakpoints << ", segments " << segments << ", corners " << corners << " (occlusion "
    << occlusion_corners << "), degenerate dropped " << degenerate;
  return m.str();
}

Extractor::Extractor(const ExtractorOptions& options, const NoiseModel& noise)
    : options_(options), noise_(noise) {
  std::string error;
  if (!options_.IsValid(&error))
    throw std::invalid_argument("features::Extractor: invalid options: " + error);
  if (!noise_.IsValid(&error))
    throw std::invalid_argument("features::Extractor: invalid noise model: " + error);
  if (options_.merge_probability > 0)
    merge_threshold_ = ChiSquareQuantile(options_.merge_probability, 2);
}

SkipReason Extractor::Check(const std::vector<ProfilePoint>& profile, Scratch* s) const {
  // One pass: the reasons keep their priority (unsorted columns first, then non-finite), and the
  // valid points' indices, coordinates and r(k) are collected on the way (the per-point passes'
  // input).
  const size_t size = profile.size();
  s->idx.resize(size);
  s->x.resize(size);
  s->z.resize(size);
  s->res.resize(size);
  s->column.resize(size);
  int* idx = s->idx.data();
  double *x = s->x.data(), *z = s->z.data(), *res = s->res.data(), *column = s->column.data();
  int valid = 0;
  bool unsorted = false, non_finite = false;
  const bool sl = noise_.kind == NoiseModel::Kind::kStructuredLight;
  // Without branches: every point is written at the next free slot, which only a valid one
  // keeps (the flags are or-ed bitwise).
  for (size_t i = 0; i < size; ++i) {
    const ProfilePoint& p = profile[i];
    unsorted |= (i > 0) & (p.column <= profile[i > 0 ? i - 1 : 0].column);
    const bool v = p.valid;
    idx[valid] = static_cast<int>(i);
    x[valid] = p.x_m;
    z[valid] = p.z_m;
    res[valid] = p.resolution_m;
    column[valid] = p.column;
    const bool resolution_ok = std::isfinite(p.resolution_m) & (p.resolution_m > 0);
    const bool finite = std::isfinite(p.x_m) & std::isfinite(p.z_m) & (resolution_ok | !sl);
    non_finite |= v & !finite;
    valid += v;
  }
  if (unsorted) return SkipReason::kUnsortedColumns;
  s->idx.resize(valid);
  if (non_finite) return SkipReason::kNonFinite;
  if (!profile.empty() && valid == 0) return SkipReason::kAllInvalid;
  if (valid < options_.min_segment_points) return SkipReason::kTooFewPoints;
  return SkipReason::kNone;
}

Features Extractor::Extract(const std::vector<ProfilePoint>& profile) {
  Features f;
  ++summary_.profiles;
  Scratch& sc = scratch_;
  const std::vector<int>& idx = sc.idx;
  f.skipped = Check(profile, &sc);
  switch (f.skipped) {
    case SkipReason::kNone:
      break;
    case SkipReason::kUnsortedColumns:
      ++summary_.unsorted_columns;
      return f;
    case SkipReason::kNonFinite:
      ++summary_.non_finite;
      return f;
    case SkipReason::kAllInvalid:
      ++summary_.all_invalid;
      return f;
    case SkipReason::kTooFewPoints:
      ++summary_.too_few_points;
      return f;
  }
  ++summary_.processed;
  const ExtractorOptions& o = options_;

  // Valid points: their sigmas, covariances (xx, xz, zz), distances from the rays' origin, split
  // thresholds; each a loop over arrays (packed square roots and divisions).
  const int n = static_cast<int>(idx.size());
  for (std::vector<double>* v : {&sc.cxx, &sc.cxz, &sc.czz, &sc.sigma, &sc.inv_tau, &sc.range,
                                 &sc.weight, &sc.ratio, &sc.jump})
    v->resize(n);
  sc.pos.resize(n);
  const double *x = sc.x.data(), *z = sc.z.data();
  const double *cxx = sc.cxx.data(), *cxz = sc.cxz.data(), *czz = sc.czz.data();
  const double *sigma = sc.sigma.data(), *range = sc.range.data();
  std::vector<Eigen::Vector2d>& pos = sc.pos;
  noise_.DescribeAll(n, x, z, sc.res.data(), sc.range.data(), sc.sigma.data(), sc.cxx.data(),
                     sc.cxz.data(), sc.czz.data());
  {
    double* inv_tau = sc.inv_tau.data();
    const double c = o.split_c, floor = o.split_floor_m;
    for (int k = 0; k < n; ++k) inv_tau[k] = 1.0 / std::max(c * sigma[k], floor);
    for (int k = 0; k < n; ++k) pos[k] = {x[k], z[k]};
  }
  const double* inv_tau = sc.inv_tau.data();
  const Eigen::Vector2d origin = noise_.Origin();

  // 1. Breakpoints: runs [run_lo, run_hi] of valid positions. With a, b the two rays (lengths
  // na, nb) and dphi between them, sin(lambda - dphi) = (sin(lambda) a.b - cos(lambda) |a x b|)
  // / (na nb), so D_max's first term na sin(dphi) / sin(lambda - dphi) is
  // na |a x b| / (sin(lambda) a.b - cos(lambda) |a x b|), and a denominator <= 0 is
  // dphi >= lambda (no trigonometric calls, one division). First the geometric rule for every
  // pair at once (a loop without branches), then the column gaps and the runs.
  Buffers& buffers = ThreadBuffers();
  std::vector<Piece>& runs = buffers.runs;
  runs.clear();
  {
    const double sin_lambda = std::sin(o.breakpoint_lambda_rad);
    const double cos_lambda = std::cos(o.breakpoint_lambda_rad);
    const double ks = o.breakpoint_sigma_factor;
    const double ox = origin.x(), oz = origin.y();
    double* jump = sc.jump.data();
    // Columns (exact in double) more than break_column_gap + 1 apart; with 0 never.
    const double column_step =
        o.break_column_gap > 0 ? o.break_column_gap + 1.0 : std::numeric_limits<double>::infinity();
    GeometricJumps(n, x, z, sc.column.data(), range, sigma, ox, oz, sin_lambda, cos_lambda, ks,
                   column_step, jump);
    int run_lo = 0;
    for (int k = 1; k < n; ++k) {
      if (jump[k] != 0) {
        f.breakpoints.push_back({idx[k - 1], idx[k], range[k - 1] <= range[k]});
        runs.push_back({run_lo, k - 1});
        run_lo = k;
      }
    }
    runs.push_back({run_lo, n - 1});
  }

  // segment() also leaves its line's normal here (computed once for both end projections).
  Eigen::Vector2d segment_normal;
  // `normal`: the line's Normal() when the caller has it.
  auto segment = [&](const Line& line, int lo, int hi, const Eigen::Vector2d* normal = nullptr) {
    Segment s;
    s.line = line;
    s.first = idx[lo];
    s.last = idx[hi];
    s.points = hi - lo + 1;
    // Line::Project's normal, once for both ends.
    const Eigen::Vector2d nn = normal ? *normal : s.line.Normal();
    segment_normal = nn;
    s.start = pos[lo] - (nn.dot(pos[lo]) - s.line.rho_m) * nn;
    s.end = pos[hi] - (nn.dot(pos[hi]) - s.line.rho_m) * nn;
    return s;
  };

  // Per run: pieces (valid positions), segments; runs_segments[r] = [first, end) in f.segments.
  std::vector<std::pair<int, int>>& run_segments = buffers.run_segments;
  std::vector<std::pair<int, int>>& seg_range = buffers.seg_range;  // valid positions of segments
  run_segments.clear();
  buffers.normals.clear();
  const std::vector<Eigen::Vector2d>& normals = buffers.normals;
  seg_range.clear();
  double* weight = sc.weight.data();
  double* ratio = sc.ratio.data();
  std::vector<Moments>& prefix = buffers.prefix;
  for (const Piece& run : runs) {
    // 2. Iterative end-point fit; split points are shared while splitting.
    std::vector<int>& cuts = buffers.cuts;
    std::vector<Piece>& stack = buffers.stack;
    cuts.assign({run.lo, run.hi});
    stack.assign({{run.lo, run.hi}});
    while (!stack.empty()) {
      const Piece pc = stack.back();
      stack.pop_back();
      if (pc.hi - pc.lo < 2) continue;
      const Eigen::Vector2d a = pos[pc.lo], d = pos[pc.hi] - pos[pc.lo];
      const double len = d.norm();
      if (len <= 0) continue;
      const double nx = -d.y() / len, nz = d.x() / len, ax = a.x(), az = a.y();
      // The ratios first (a loop over arrays), then the first point of the largest.
      for (int k = pc.lo + 1; k < pc.hi; ++k)
        ratio[k] = std::abs(nx * (x[k] - ax) + nz * (z[k] - az)) * inv_tau[k];
      // The largest ratio in four independent lanes (no chain of dependent comparisons), then
      // its first point: the point a single scan with a strict > would keep.
      double lane[4] = {1.0, 1.0, 1.0, 1.0};
      int k = pc.lo + 1;
      for (; k + 4 <= pc.hi; k += 4)
        for (int j = 0; j < 4; ++j) lane[j] = ratio[k + j] > lane[j] ? ratio[k + j] : lane[j];
      for (int j = 0; k < pc.hi; ++k, ++j) lane[j] = ratio[k] > lane[j] ? ratio[k] : lane[j];
      double best_ratio = 1.0;
      for (double l : lane) best_ratio = l > best_ratio ? l : best_ratio;
      int best = -1;
      if (best_ratio > 1.0)
        for (k = pc.lo + 1; k < pc.hi; ++k)
          if (ratio[k] == best_ratio) {
            best = k;
            break;
          }
      if (best < 0) continue;
      cuts.push_back(best);
      stack.push_back({pc.lo, best});
      stack.push_back({best, pc.hi});
    }
    std::sort(cuts.begin(), cuts.end());
    // Final pieces without their inner split points; short ones dropped.
    std::vector<Piece>& pieces = buffers.pieces;
    pieces.clear();
    for (size_t c = 0; c + 1 < cuts.size(); ++c) {
      const int lo = c == 0 ? cuts[c] : cuts[c] + 1;
      const int hi = c + 2 == cuts.size() ? cuts[c + 1] : cuts[c + 1] - 1;
      const int count = hi - lo + 1;
      // Fewer points than min_segment_points: kept (with 3 or more) when the chord is at least
      // min_segment_length_m long (an arm seen at a slant: few beams, long in metres).
      if (count >= o.min_segment_points ||
          (o.min_segment_length_m > 0 && count >= 3 &&
           (pos[hi] - pos[lo]).squaredNorm() >= o.min_segment_length_m * o.min_segment_length_m))
        pieces.push_back({lo, hi});
    }
    // Trial fits in O(1) from running weighted moments: each point's weight is 1 / (n^T S n)
    // with n the normal of its IEPF piece's chord (a first-pass normal; 1 / trace S for a point
    // in no piece), prefix sums over the run, and the closed-form weighted TLS with its
    // covariance from the moments (the Gauss-Newton information without the weights' own
    // dependence on alpha). Merging and boundary refinement work on these; only the final
    // segments get the full maximum-likelihood fit (FitLineFrom, started from the trial line).
    // (Pieces are in order and disjoint: the trace weight only for the points between them.)
    int uncovered = run.lo;
    for (const Piece& pc : pieces) {
      const Eigen::Vector2d d = pos[pc.hi] - pos[pc.lo];
      const double len = d.norm();
      if (!(len > 0)) continue;
      for (; uncovered < pc.lo; ++uncovered)
        weight[uncovered] = 1.0 / (cxx[uncovered] + czz[uncovered]);
      const double nx = -d.y() / len, nz = d.x() / len;
      for (int k = pc.lo; k <= pc.hi; ++k)
        weight[k] = 1.0 / (nx * (cxx[k] * nx + cxz[k] * nz) + nz * (cxz[k] * nx + czz[k] * nz));
      uncovered = pc.hi + 1;
    }
    for (; uncovered <= run.hi; ++uncovered)
      weight[uncovered] = 1.0 / (cxx[uncovered] + czz[uncovered]);
    const Eigen::Vector2d ref = pos[run.lo];
    prefix.assign(static_cast<size_t>(run.hi - run.lo + 2), Moments{});
    for (int k = run.lo; k <= run.hi; ++k)
      prefix[k - run.lo + 1] = prefix[k - run.lo].Plus(weight[k], pos[k] - ref);
    Eigen::Vector2d trial_normal;  // the last trial line's normal
    auto trial = [&](int lo, int hi) {
      return prefix[hi - run.lo + 1].Minus(prefix[lo - run.lo]).Line(ref, &trial_normal);
    };
    // A degenerate piece (e.g. coincident points) has no line: dropped and counted.
    std::vector<Segment>& segs = buffers.segs;
    segs.clear();
    for (size_t p = 0; p < pieces.size();) {
      const Line l = trial(pieces[p].lo, pieces[p].hi);
      Segment s = segment(l, pieces[p].lo, pieces[p].hi, &trial_normal);
      if (Finite(s)) {
        segs.push_back(s);
        ++p;
      } else {
        ++summary_.degenerate;
        pieces.erase(pieces.begin() + p);
      }
    }
    // 3. Merge the most similar adjacent pair while one passes the test.
    while (merge_threshold_ > 0 && segs.size() > 1) {
      size_t best = 0;
      double best_chi2 = std::numeric_limits<double>::infinity();
      for (size_t s = 0; s + 1 < segs.size(); ++s) {
        const double chi2 = SameLineChi2(segs[s].line, segs[s + 1].line);
        if (chi2 < best_chi2) {
          best_chi2 = chi2;
          best = s;
        }
      }
      if (!(best_chi2 < merge_threshold_)) break;
      const Line l = trial(pieces[best].lo, pieces[best + 1].hi);
      const Segment m = segment(l, pieces[best].lo, pieces[best + 1].hi, &trial_normal);
      if (!Finite(m)) break;
      pieces[best].hi = pieces[best + 1].hi;
      pieces.erase(pieces.begin() + best + 1);
      segs.erase(segs.begin() + best + 1);
      segs[best] = m;
    }
    // A piece shorter than min_arm_length_m between two others (IEPF split twice near one
    // corner) can make no corner and keeps its neighbours from making one: with
    // drop_short_inner_pieces its points go to the boundary refinement of its neighbours.
    if (o.drop_short_inner_pieces) {
      for (size_t p = 1; p + 1 < segs.size();) {
        if (segs[p].Length() < o.min_arm_length_m &&
            pieces[p + 1].lo - pieces[p - 1].hi - 1 <= o.refine_window) {
          segs.erase(segs.begin() + p);
          pieces.erase(pieces.begin() + p);
        } else {
          ++p;
        }
      }
    }
    // Boundary refinement: the split point of IEPF is the point farthest from a chord, not
    // necessarily the corner. Each boundary between adjacent pieces moves to the split k (within
    // refine_window points) that minimises the whitened squared distances of the points between
    // to their pieces' (trial) lines. No point is dropped
    // there.
    for (size_t s = 0; s + 1 < segs.size(); ++s) {
      Piece& a = pieces[s];
      Piece& b = pieces[s + 1];
      const int lo = std::max(a.lo + o.min_segment_points - 1, a.hi - o.refine_window);
      const int hi = std::min(b.hi - o.min_segment_points, b.lo + o.refine_window);
      if (lo > hi) continue;
      // Whitened squared distances of the points lo..hi+1 to each line; the split k keeps
      // lo..k on a's line and k+1..hi+1 on b's.
      const int m = hi - lo + 2;
      std::vector<double>&ca = buffers.ca, &cb = buffers.cb;
      ca.resize(m);
      cb.resize(m);
      for (int line = 0; line < 2; ++line) {
        const Line& l = segs[s + line].line;
        const Eigen::Vector2d nn = l.Normal();
        const double nx = nn.x(), nz = nn.y();
        for (int i = 0; i < m; ++i) {
          const int k = lo + i;
          const double d = (nx * x[k] + nz * z[k]) - l.rho_m;
          (line == 0 ? ca : cb)[i] =
              d * d / (nx * (cxx[k] * nx + cxz[k] * nz) + nz * (cxz[k] * nx + czz[k] * nz));
        }
      }
      double cost = 0;  // k = lo - 1: everything on b's line
      for (int i = 0; i < m; ++i) cost += cb[i];
      int best = a.hi;
      double best_cost = std::numeric_limits<double>::infinity();
      for (int k = lo; k <= hi; ++k) {
        cost += ca[k - lo] - cb[k - lo];
        if (cost < best_cost) {
          best_cost = cost;
          best = k;
        }
      }
      if (best != a.hi) a.moved = true;
      if (best + 1 != b.lo) b.moved = true;
      a.hi = best;
      b.lo = best + 1;
    }
    // The final segments: the maximum-likelihood fit from the trial line of each piece (the one
    // fitted already unless the refinement moved its ends: the same moments, the same line).
    {
      size_t out = 0;
      for (size_t s = 0; s < segs.size(); ++s) {
        const Line start = pieces[s].moved ? trial(pieces[s].lo, pieces[s].hi) : segs[s].line;
        const int count = pieces[s].hi - pieces[s].lo + 1;
        const int lo = pieces[s].lo;
        Segment g = segment(FitLineFrom(start, x + lo, z + lo, cxx + lo, cxz + lo, czz + lo,
                                        static_cast<size_t>(count), kFinalFitStopSigma),
                            lo, pieces[s].hi);
        if (!Finite(g)) {
          ++summary_.degenerate;
          continue;
        }
        segs[out] = g;
        pieces[out] = pieces[s];
        buffers.normals.push_back(segment_normal);
        ++out;
      }
      segs.resize(out);
      pieces.resize(out);
    }
    const int first = static_cast<int>(f.segments.size());
    for (size_t s = 0; s < segs.size(); ++s) {
      f.segments.push_back(segs[s]);
      seg_range.push_back({pieces[s].lo, pieces[s].hi});
    }
    run_segments.push_back({first, static_cast<int>(f.segments.size())});
  }

  // 4. Corners, in column order: occlusion corners at run starts, intersections inside runs,
  // occlusion corners at run ends.
  const double sin_min = std::sin(o.min_corner_angle_rad);
  // A one-line corner at the near side's end (point k, k_in its neighbour in the run) on segment
  // seg; `wild_first`: the hidden side is theta1 (the near side follows the jump). The true edge
  // lies on the line somewhere between ray k and the next column's ray (a uniform offset), and
  // both sensors' noise is along their rays, so the ray directions are known: the corner is the
  // line's intersection with the ray half a column past ray k (the angular step per column from
  // rays k and k_in), its covariance the line's covariance propagated to that intersection plus
  // g^2/12 along the line, g the line's length between ray k and the next column's ray.
  auto occlusion = [&](int k, int k_in, int seg, bool wild_first) {
    const Segment& s = f.segments[seg];
    Corner c;
    c.kind = Corner::kOcclusion;
    const Eigen::Vector2d uk = (pos[k] - origin) / range[k];
    const Eigen::Vector2d ui = (pos[k_in] - origin) / range[k_in];
    const double cross = ui.x() * uk.y() - ui.y() * uk.x();
    const double columns =
        std::max(1, std::abs(profile[idx[k]].column - profile[idx[k_in]].column));
    const double step = std::atan2(std::abs(cross), ui.dot(uk)) / columns;  // per column
    const double sign = cross >= 0 ? 1.0 : -1.0;  // rays turn from k_in to k this way
    // The line's intersection with the ray o + s u, its s and ds/d(alpha, rho).
    const Eigen::Vector2d nrm = normals[seg], t = DirectionOf(nrm);
    auto on_ray = [&](double turn, Eigen::Vector2d* p, Eigen::RowVector2d* ds) {
      // cos(+0) = 1 and sin(+0) = +0 exactly: no calls for the ray itself.
      const double ct = turn == 0.0 ? 1.0 : std::cos(turn), st = turn == 0.0 ? 0.0 : std::sin(turn);
      const Eigen::Vector2d u(ct * uk.x() - st * uk.y(), st * uk.x() + ct * uk.y());
      const double nu = nrm.dot(u), num = s.line.rho_m - nrm.dot(origin);
      const double sr = num / nu;
      *p = origin + sr * u;
      if (ds) *ds << (-t.dot(origin) * nu - num * t.dot(u)) / (nu * nu), 1.0 / nu;
      return u;
    };
    Eigen::Vector2d p_edge, p_k;
    Eigen::RowVector2d ds;
    const Eigen::Vector2d u = on_ray(0.5 * sign * step, &c.position, &ds);
    on_ray(0.0, &p_k, nullptr);
    on_ray(sign * step, &p_edge, nullptr);
    const double g = (p_edge - p_k).norm();
    const Eigen::Matrix2d jc = u * ds * s.line.covariance * ds.transpose() * u.transpose();
    c.covariance.topLeftCorner<2, 2>() = jc + g * g / 12.0 * t * t.transpose();
    const double theta = LeavingAngle(t, c.position, wild_first ? s.end : s.start);
    const int a = wild_first ? 3 : 2;  // the visible angle's row
    c.covariance(a, a) = s.line.covariance(0, 0);
    (wild_first ? c.theta2_rad : c.theta1_rad) = theta;
    (wild_first ? c.wild1 : c.wild2) = true;
    (wild_first ? c.segment2 : c.segment1) = seg;
    return c;
  };
  // Is the jump from near point k (on segment seg) to far point k_far an occluding edge? The far
  // side must be farther by occlusion_jump_sigma (range difference against its sigma), and the
  // near side's line must meet the ray to k at occlusion_min_incidence or more.
  const double sin_incidence = std::sin(o.occlusion_min_incidence_rad);
  auto occluding = [&](int k, int k_far, int seg) {
    const double dr = range[k_far] - range[k];
    if (o.occlusion_jump_sigma > 0 &&
        !(dr >
          o.occlusion_jump_sigma * std::sqrt(sigma[k] * sigma[k] + sigma[k_far] * sigma[k_far])))
      return false;
    if (o.occlusion_min_incidence_rad > 0) {
      // |sin| of the angle between the line and the ray o -> p_k: |t x (p_k - o)| / |p_k - o|.
      const Eigen::Vector2d t = DirectionOf(normals[seg]), ray = pos[k] - origin;
      if (std::abs(t.x() * ray.y() - t.y() * ray.x()) < sin_incidence * range[k]) return false;
    }
    return true;
  };
  for (size_t r = 0; r < runs.size(); ++r) {
    const auto [s0, s1] = run_segments[r];
    // The jump before this run, near side after it (this run's first point).
    if (o.occlusion_corners && r > 0 && !f.breakpoints[r - 1].near_before && s1 > s0 &&
        seg_range[s0].first == runs[r].lo && f.segments[s0].Length() >= o.min_arm_length_m &&
        occluding(runs[r].lo, runs[r].lo - 1, s0)) {
      f.corners.push_back(occlusion(runs[r].lo, runs[r].lo + 1, s0, true));
    }
    for (int s = s0; s + 1 < s1; ++s) {
      const Segment& a = f.segments[s];
      const Segment& b = f.segments[s + 1];
      if (std::abs(std::sin(a.line.alpha_rad - b.line.alpha_rad)) <= sin_min) continue;
      if (a.Length() < o.min_arm_length_m || b.Length() < o.min_arm_length_m) continue;
      Eigen::Vector2d p;
      Eigen::Matrix<double, 2, 4> jp;
      if (!Intersect(a.line, b.line, normals[s], normals[s + 1], &p, &jp)) continue;
      if ((p - a.end).norm() > o.max_corner_gap_m || (p - b.start).norm() > o.max_corner_gap_m)
        continue;
      Corner c;
      c.position = p;
      c.theta1_rad = LeavingAngle(DirectionOf(normals[s]), p, a.start);
      c.theta2_rad = LeavingAngle(DirectionOf(normals[s + 1]), p, b.end);
      c.segment1 = s;
      c.segment2 = s + 1;
      // (x, z, theta1, theta2) from (alpha1, rho1, alpha2, rho2): theta_i = alpha_i +- pi/2.
      Eigen::Matrix4d j = Eigen::Matrix4d::Zero();
      j.topRows<2>() = jp;
      j(2, 0) = 1;
      j(3, 2) = 1;
      Eigen::Matrix4d in = Eigen::Matrix4d::Zero();
      in.topLeftCorner<2, 2>() = a.line.covariance;
      in.bottomRightCorner<2, 2>() = b.line.covariance;
      c.covariance = j * in * j.transpose();
      f.corners.push_back(c);
    }
    // The jump after this run, near side before it (this run's last point).
    if (o.occlusion_corners && r + 1 < runs.size() && f.breakpoints[r].near_before && s1 > s0 &&
        seg_range[s1 - 1].second == runs[r].hi &&
        f.segments[s1 - 1].Length() >= o.min_arm_length_m &&
        occluding(runs[r].hi, runs[r].hi + 1, s1 - 1)) {
      f.corners.push_back(occlusion(runs[r].hi, runs[r].hi - 1, s1 - 1, false));
    }
  }
  // Nothing non-finite leaves: a corner of nearly parallel lines far away can overflow.
  const size_t before = f.corners.size();
  f.corners.erase(std::remove_if(f.corners.begin(), f.corners.end(),
                                 [](const Corner& c) {
                                   return !c.position.allFinite() || !c.covariance.allFinite() ||
                                          !std::isfinite(c.theta1_rad) ||
                                          !std::isfinite(c.theta2_rad);
                                 }),
                  f.corners.end());
  summary_.degenerate += static_cast<int64_t>(before - f.corners.size());
  summary_.breakpoints += static_cast<int64_t>(f.breakpoints.size());
  summary_.segments += static_cast<int64_t>(f.segments.size());
  for (const Corner& c : f.corners) {
    ++summary_.corners;
    if (c.kind == Corner::kOcclusion) ++summary_.occlusion_corners;
  }
  return f;
}

}  // namespace civnav::features
