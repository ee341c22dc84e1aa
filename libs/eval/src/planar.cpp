#include "civnav/eval/planar.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "civnav/core/planar_fit.h"
#include "civnav/eval/scoring.h"

namespace civnav::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool Finite(const PlanarEstimate& e) { return std::isfinite(e.x) && std::isfinite(e.y); }

core::PlanarFit PairsOf(const std::vector<Point2>& p, const std::vector<Point2>& q) {
  if (p.size() != q.size()) throw std::invalid_argument("Fit2D: estimate and truth sizes differ");
  core::PlanarFit fit;
  for (size_t i = 0; i < p.size(); ++i) fit.Add(p[i].x, p[i].y, q[i].x, q[i].y);
  return fit;
}

Fit2D FromPlanar(const core::PlanarTransform& t) { return {t.theta, t.scale, t.tx, t.ty}; }
core::PlanarTransform ToPlanar(const Fit2D& f) { return {f.theta, f.scale, f.tx, f.ty}; }

std::vector<Point2> Points(const std::vector<Matched>& v, bool truth) {
  std::vector<Point2> out;
  out.reserve(v.size());
  for (const Matched& m : v) {
    const PlanarEstimate& e = truth ? m.truth : m.estimate;
    out.push_back({e.x, e.y});
  }
  return out;
}

// Fills the fits (unless `fixed`), the errors and the summaries of s->matched.
void Finish(PlanarScore* s, const Fit2D* fixed) {
  const std::vector<Point2> est = Points(s->matched, false), gt = Points(s->matched, true);
  s->rigid = fixed ? *fixed : FitRigid2D(est, gt);
  s->similarity = FitSimilarity2D(est, gt);
  std::vector<double> e0, e1, e2, n0, n1;
  size_t no_cov = 0;
  for (Matched& m : s->matched) {
    const PlanarEstimate f = s->rigid.Apply(m.estimate);
    const Point2 g = s->similarity.Apply(Point2{m.estimate.x, m.estimate.y});
    m.error_m = std::hypot(m.estimate.x - m.truth.x, m.estimate.y - m.truth.y);
    m.error_fit_m = std::hypot(f.x - m.truth.x, f.y - m.truth.y);
    m.nees = Nees2(m.estimate.x - m.truth.x, m.estimate.y - m.truth.y, m.estimate.sxx,
                   m.estimate.sxy, m.estimate.syy);
    m.nees_fit = Nees2(f.x - m.truth.x, f.y - m.truth.y, f.sxx, f.sxy, f.syy);
    e0.push_back(m.error_m);
    e1.push_back(m.error_fit_m);
    e2.push_back(std::hypot(g.x - m.truth.x, g.y - m.truth.y));
    if (std::isfinite(m.nees)) {
      n0.push_back(m.nees);
      n1.push_back(m.nees_fit);
    } else {
      ++no_cov;
    }
  }
  s->truth_frame = Summarize(e0);
  s->fitted = Summarize(e1);
  s->similarity_fitted = Summarize(e2);
  s->nees = SummarizeNees(n0);
  s->nees_fitted = SummarizeNees(n1);
  s->nees.skipped = s->nees_fitted.skipped = no_cov;
}

}  // namespace

bool PlanarEstimate::HasCovariance() const {
  return std::isfinite(sxx) && std::isfinite(sxy) && std::isfinite(syy) && sxx > 0 &&
         sxx * syy - sxy * sxy > 0;
}

Point2 Fit2D::Apply(const Point2& p) const {
  Point2 out;
  ToPlanar(*this).Apply(p.x, p.y, &out.x, &out.y);
  return out;
}

PlanarEstimate Fit2D::Apply(const PlanarEstimate& e) const {
  PlanarEstimate out = e;
  const Point2 p = Apply(Point2{e.x, e.y});
  out.x = p.x;
  out.y = p.y;
  out.theta = std::remainder(e.theta + theta, 2 * M_PI);
  ToPlanar(*this).Transform(&out.sxx, &out.sxy, &out.syy);
  return out;
}

Fit2D FitRigid2D(const std::vector<Point2>& estimate, const std::vector<Point2>& truth) {
  return FromPlanar(PairsOf(estimate, truth).Rigid());
}

Fit2D FitSimilarity2D(const std::vector<Point2>& estimate, const std::vector<Point2>& truth) {
  return FromPlanar(PairsOf(estimate, truth).Similarity());
}

ErrorSummary Summarize(std::vector<double> errors) {
  ErrorSummary s;
  s.n = errors.size();
  if (errors.empty()) return s;
  double sum = 0, sq = 0;
  for (double e : errors) {
    sum += e;
    sq += e * e;
  }
  const double n = static_cast<double>(errors.size());
  s.mean = sum / n;
  s.rms = std::sqrt(sq / n);
  std::sort(errors.begin(), errors.end());
  s.max = errors.back();
  const size_t h = errors.size() / 2;
  s.median = errors.size() % 2 ? errors[h] : 0.5 * (errors[h - 1] + errors[h]);
  return s;
}

double Nees2(double ex, double ey, double sxx, double sxy, double syy) {
  const double det = sxx * syy - sxy * sxy;
  if (!std::isfinite(det) || !(sxx > 0) || !(det > 0) || !std::isfinite(ex) || !std::isfinite(ey))
    return kNaN;
  return (syy * ex * ex - 2 * sxy * ex * ey + sxx * ey * ey) / det;
}

NeesSummary SummarizeNees(const std::vector<double>& nees, int dof) {
  NeesSummary s;
  double sum = 0;
  for (double v : nees) {
    if (std::isfinite(v)) {
      ++s.n;
      sum += v;
    } else {
      ++s.skipped;
    }
  }
  if (s.n == 0) return s;
  s.mean = sum / static_cast<double>(s.n);
  const auto band = NeesBand(dof, s.n);
  s.lo = band.first;
  s.hi = band.second;
  return s;
}

MapScore ScoreMap(const std::vector<PlanarEstimate>& estimate,
                  const std::vector<PlanarEstimate>& truth) {
  MapScore s;
  s.truth_count = truth.size();
  std::map<int32_t, const PlanarEstimate*> by_id;
  for (const PlanarEstimate& e : estimate) {
    if (Finite(e)) by_id[e.id] = &e;
  }
  std::map<int32_t, bool> in_truth;
  for (const PlanarEstimate& t : truth) {
    in_truth[t.id] = true;
    const auto it = by_id.find(t.id);
    if (it == by_id.end()) {
      s.missing.push_back(t.id);
      continue;
    }
    Matched m;
    m.estimate = *it->second;
    m.truth = t;
    s.matched.push_back(m);
  }
  for (const PlanarEstimate& e : estimate) {
    if (!in_truth.count(e.id)) s.extra.push_back(e.id);
  }
  std::sort(s.missing.begin(), s.missing.end());
  std::sort(s.extra.begin(), s.extra.end());
  s.extra.erase(std::unique(s.extra.begin(), s.extra.end()), s.extra.end());
  Finish(&s, nullptr);
  return s;
}

PathScore ScorePath(const std::vector<PlanarEstimate>& estimate,
                    const std::vector<PlanarEstimate>& truth, int64_t tolerance_us,
                    const Fit2D* fit) {
  PathScore s;
  s.truth_count = truth.size();
  std::vector<PlanarEstimate> est;
  for (const PlanarEstimate& e : estimate) {
    if (Finite(e)) est.push_back(e);
  }
  s.estimate_count = est.size();
  std::stable_sort(est.begin(), est.end(), [](const PlanarEstimate& a, const PlanarEstimate& b) {
    return a.utime < b.utime;
  });
  std::vector<PlanarEstimate> gt = truth;
  std::stable_sort(gt.begin(), gt.end(), [](const PlanarEstimate& a, const PlanarEstimate& b) {
    return a.utime < b.utime;
  });
  double covered_us = 0;
  for (size_t i = 0; i < gt.size(); ++i) {
    const int64_t t = gt[i].utime;
    auto it = std::lower_bound(est.begin(), est.end(), t,
                               [](const PlanarEstimate& e, int64_t u) { return e.utime < u; });
    const PlanarEstimate* best = nullptr;
    int64_t best_dt = 0;
    for (auto c : {it, it == est.begin() ? est.end() : it - 1}) {
      if (c == est.end()) continue;
      const int64_t dt = c->utime > t ? c->utime - t : t - c->utime;
      if (best == nullptr || dt < best_dt) {
        best = &*c;
        best_dt = dt;
      }
    }
    if (best == nullptr || best_dt > tolerance_us) continue;
    Matched m;
    m.estimate = *best;
    m.truth = gt[i];
    s.matched.push_back(m);
    const double before = i > 0 ? 0.5 * static_cast<double>(t - gt[i - 1].utime) : 0.0;
    const double after = i + 1 < gt.size() ? 0.5 * static_cast<double>(gt[i + 1].utime - t) : 0.0;
    covered_us += before + after;
  }
  if (!gt.empty()) {
    const double span_us = static_cast<double>(gt.back().utime - gt.front().utime);
    s.truth_span_s = 1e-6 * span_us;
    s.coverage = span_us > 0 ? covered_us / span_us : (s.matched.empty() ? 0.0 : 1.0);
  }
  Finish(&s, fit);
  return s;
}

}  // namespace civnav::eval
