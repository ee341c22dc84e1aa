#include "civnav/beacons/trilateration.h"

#include <algorithm>
#include <cmath>

namespace civnav::beacons {

bool TrilaterationOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* what) {
    if (error) *error = what;
    return false;
  };
  if (!(std::isfinite(dz_m))) return fail("dz_m must be finite");
  if (!(sigma_m > 0.0 && std::isfinite(sigma_m))) return fail("sigma_m must be > 0");
  if (min_samples < 3) return fail("min_samples must be >= 3");
  if (!(min_baseline_m > 0.0)) return fail("min_baseline_m must be > 0");
  if (!(decide_chi2 >= 0.0)) return fail("decide_chi2 must be >= 0");
  if (!(max_rms_sigma > 0.0)) return fail("max_rms_sigma must be > 0");
  if (!(max_sigma_m > 0.0)) return fail("max_sigma_m must be > 0");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(max_outlier_fraction >= 0.0 && max_outlier_fraction < 0.5)) {
    return fail("max_outlier_fraction must be in [0, 0.5)");
  }
  return true;
}

const char* ToString(TrilaterationStatus s) {
  switch (s) {
    case TrilaterationStatus::kTooFewSamples:
      return "too_few_samples";
    case TrilaterationStatus::kTooLittleBaseline:
      return "too_little_baseline";
    case TrilaterationStatus::kInconsistent:
      return "inconsistent";
    case TrilaterationStatus::kAmbiguous:
      return "ambiguous";
    case TrilaterationStatus::kUnique:
      return "unique";
  }
  return "?";
}

namespace {

struct Fit {
  double x, y, chi2;
  double a, b, c;  // J^T J (normalised by sigma^2)
  bool ok;
};

// Gauss-Newton with Levenberg damping on sum_i ((|p - p_i|_dz - r_i) / sigma)^2.
Fit Refine(const std::vector<RangeSample>& s, double x, double y, const TrilaterationOptions& o) {
  const double w = 1.0 / (o.sigma_m * o.sigma_m);
  auto cost = [&](double bx, double by) {
    double c = 0.0;
    for (const RangeSample& r : s) {
      const double dx = bx - r.x, dy = by - r.y;
      const double e = std::sqrt(dx * dx + dy * dy + o.dz_m * o.dz_m) - r.range_m;
      c += e * e * w;
    }
    return c;
  };
  double lambda = 1e-3;
  double c0 = cost(x, y);
  Fit f{x, y, c0, 0, 0, 0, false};
  for (int it = 0; it < o.max_iterations; ++it) {
    double a = 0, b = 0, c = 0, gx = 0, gy = 0;
    for (const RangeSample& r : s) {
      const double dx = x - r.x, dy = y - r.y;
      const double d = std::sqrt(dx * dx + dy * dy + o.dz_m * o.dz_m);
      if (d < 1e-9) continue;
      const double jx = dx / d, jy = dy / d, e = d - r.range_m;
      a += jx * jx * w;
      b += jx * jy * w;
      c += jy * jy * w;
      gx += jx * e * w;
      gy += jy * e * w;
    }
    f.a = a, f.b = b, f.c = c;
    bool stepped = false;
    for (int tries = 0; tries < 10 && !stepped; ++tries) {
      const double aa = a * (1 + lambda), cc = c * (1 + lambda);
      const double det = aa * cc - b * b;
      if (!(det > 0)) {
        lambda *= 10;
        continue;
      }
      const double sx = -(cc * gx - b * gy) / det, sy = -(aa * gy - b * gx) / det;
      const double c1 = cost(x + sx, y + sy);
      if (c1 <= c0) {
        x += sx, y += sy;
        const bool small = std::hypot(sx, sy) < 1e-6;
        c0 = c1;
        lambda = std::max(lambda * 0.1, 1e-9);
        stepped = true;
        if (small) it = o.max_iterations;
      } else {
        lambda *= 10;
      }
    }
    if (!stepped) break;
  }
  f.x = x, f.y = y, f.chi2 = c0;
  f.ok = std::isfinite(x) && std::isfinite(y) && std::isfinite(c0);
  return f;
}

bool Covariance(const Fit& f, BeaconHypothesis& h) {
  const double det = f.a * f.c - f.b * f.b;
  if (!(det > 0)) return false;
  h.x = f.x, h.y = f.y, h.chi2 = f.chi2;
  h.sxx = f.c / det, h.sxy = -f.b / det, h.syy = f.a / det;
  return std::isfinite(h.sxx) && std::isfinite(h.syy);
}

double CappedCost(const std::vector<RangeSample>& s, const Fit& f, const TrilaterationOptions& o) {
  double c = 0.0;
  for (const RangeSample& r : s) {
    const double dx = f.x - r.x, dy = f.y - r.y;
    const double e = (std::sqrt(dx * dx + dy * dy + o.dz_m * o.dz_m) - r.range_m) / o.sigma_m;
    c += std::min(e * e, 9.0);
  }
  return c;
}

double MaxSigma(const BeaconHypothesis& h) {
  const double tr = h.sxx + h.syy, det = h.sxx * h.syy - h.sxy * h.sxy;
  const double l = 0.5 * tr + std::sqrt(std::max(0.25 * tr * tr - det, 0.0));
  return std::sqrt(l);
}

}  // namespace

namespace {

// One fit on all of `samples`; on kInconsistent, hypotheses[0] holds the best fit (count 0).
TrilaterationResult Solve(const std::vector<RangeSample>& samples, const TrilaterationOptions& o) {
  TrilaterationResult res;
  const size_t n = samples.size();
  if (static_cast<int>(n) < std::max(3, o.min_samples)) return res;
  // Principal axis of the robot positions.
  double mx = 0, my = 0;
  for (const RangeSample& s : samples) mx += s.x, my += s.y;
  mx /= n, my /= n;
  double cxx = 0, cxy = 0, cyy = 0;
  for (const RangeSample& s : samples) {
    cxx += (s.x - mx) * (s.x - mx), cxy += (s.x - mx) * (s.y - my), cyy += (s.y - my) * (s.y - my);
  }
  const double angle = 0.5 * std::atan2(2 * cxy, cxx - cyy);
  const double ux = std::cos(angle), uy = std::sin(angle), vx = -uy, vy = ux;
  double amin = 1e300, amax = -1e300;
  // Linear fit along the axis: h^2 - a^2 - b^2 = -2 a A + K  (K = A^2 + B^2).
  double saa = 0, sa = 0, sy = 0, say = 0;
  for (const RangeSample& s : samples) {
    const double a = (s.x - mx) * ux + (s.y - my) * uy;
    const double b = (s.x - mx) * vx + (s.y - my) * vy;
    amin = std::min(amin, a), amax = std::max(amax, a);
    const double h2 = std::max(s.range_m * s.range_m - o.dz_m * o.dz_m, 0.0);
    const double t = h2 - a * a - b * b;
    saa += a * a, sa += a, sy += t, say += a * t;
  }
  res.baseline_m = amax - amin;
  res.status = TrilaterationStatus::kTooLittleBaseline;
  if (!(res.baseline_m >= o.min_baseline_m)) return res;
  // Solve [ -2 saa  sa ; -2 sa  n ] [A K]^T = [say sy]^T.
  const double det = -2 * saa * n + 2 * sa * sa;
  if (!(std::fabs(det) > 1e-12)) return res;
  const double A = (say * n - sa * sy) / det;
  const double K = (-2 * saa * sy + 2 * sa * say) / det;
  const double B = std::max(std::sqrt(std::max(K - A * A, 0.0)), 1.0);
  Fit fits[2];
  for (int k = 0; k < 2; ++k) {
    const double b = k == 0 ? B : -B;
    fits[k] = Refine(samples, mx + A * ux + b * vx, my + A * uy + b * vy, o);
  }
  if (!fits[0].ok && !fits[1].ok) {
    res.status = TrilaterationStatus::kInconsistent;
    return res;
  }
  if (!fits[0].ok || (fits[1].ok && fits[1].chi2 < fits[0].chi2)) std::swap(fits[0], fits[1]);
  BeaconHypothesis best, other;
  if (!Covariance(fits[0], best) || MaxSigma(best) > o.max_sigma_m) return res;
  if (std::sqrt(best.chi2 / n) > o.max_rms_sigma) {
    res.status = TrilaterationStatus::kInconsistent;
    res.hypotheses[0] = best;
    return res;
  }
  res.hypotheses[0] = best;
  res.count = 1;
  res.status = TrilaterationStatus::kUnique;
  const bool distinct = fits[1].ok && std::hypot(fits[1].x - fits[0].x, fits[1].y - fits[0].y) >
                                          std::max(3.0 * MaxSigma(best), 3.0 * o.sigma_m);
  // The mirror is decided on residuals capped at 3 sigma: a few non-line-of-sight ranges must not
  // pick the wrong image (they may, with the plain chi-square, by more than decide_chi2).
  const double gap = CappedCost(samples, fits[1], o) - CappedCost(samples, fits[0], o);
  if (distinct && gap < o.decide_chi2 && Covariance(fits[1], other) &&
      MaxSigma(other) <= o.max_sigma_m) {
    res.hypotheses[1] = other;
    res.count = 2;
    res.status = TrilaterationStatus::kAmbiguous;
  }
  return res;
}

}  // namespace

TrilaterationResult Trilaterate(const std::vector<RangeSample>& samples,
                                const TrilaterationOptions& o) {
  // Non-line-of-sight readings: drop the worst-fitting sample and refit, up to
  // max_outlier_fraction.
  std::vector<RangeSample> kept = samples;
  const auto max_drop = static_cast<size_t>(o.max_outlier_fraction * samples.size());
  TrilaterationResult r = Solve(kept, o);
  size_t dropped = 0;
  while (r.status == TrilaterationStatus::kInconsistent && dropped < max_drop) {
    const BeaconHypothesis& h = r.hypotheses[0];
    size_t worst = 0;
    double worst_e = -1.0;
    for (size_t i = 0; i < kept.size(); ++i) {
      const double dx = h.x - kept[i].x, dy = h.y - kept[i].y;
      const double e = std::fabs(std::sqrt(dx * dx + dy * dy + o.dz_m * o.dz_m) - kept[i].range_m);
      if (e > worst_e) worst_e = e, worst = i;
    }
    kept.erase(kept.begin() + static_cast<std::ptrdiff_t>(worst));
    ++dropped;
    r = Solve(kept, o);
  }
  r.dropped = static_cast<int>(dropped);
  return r;
}

}  // namespace civnav::beacons
