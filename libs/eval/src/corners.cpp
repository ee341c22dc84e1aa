#include "civnav/eval/corners.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace civnav::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(pos));
  const size_t j = std::min(i + 1, v.size() - 1);
  return v[i] + (pos - static_cast<double>(i)) * (v[j] - v[i]);
}

double Ratio(size_t a, size_t b) {
  return b == 0 ? kNaN : static_cast<double>(a) / static_cast<double>(b);
}

}  // namespace

double EvalCorner::Range() const { return std::hypot(x_m, z_m); }

double PositionSigma(double cxx, double cxz, double czz) {
  const double m = 0.5 * (cxx + czz);
  const double d = std::sqrt(0.25 * (cxx - czz) * (cxx - czz) + cxz * cxz);
  const double l = m + d;
  return std::isfinite(l) && l > 0 ? std::sqrt(l) : 0;
}

bool MatchOptions::IsValid() const {
  return min_radius_m >= 0 && std::isfinite(min_radius_m) && sigma_factor >= 0 &&
         std::isfinite(sigma_factor) && max_range_m > 0;
}

std::vector<CornerMatch> MatchCorners(const std::vector<EvalCorner>& truth,
                                      const std::vector<EvalCorner>& detections,
                                      const MatchOptions& o) {
  std::vector<CornerMatch> pairs;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (!(truth[i].Range() <= o.max_range_m)) continue;
    for (size_t j = 0; j < detections.size(); ++j) {
      const EvalCorner& d = detections[j];
      if (!(d.Range() <= o.max_range_m)) continue;
      const double dist = std::hypot(truth[i].x_m - d.x_m, truth[i].z_m - d.z_m);
      if (dist <= std::max(o.min_radius_m, o.sigma_factor * d.sigma_m))
        pairs.push_back({i, j, dist});
    }
  }
  std::stable_sort(pairs.begin(), pairs.end(), [](const CornerMatch& a, const CornerMatch& b) {
    return a.distance_m < b.distance_m;
  });
  std::vector<bool> used_t(truth.size(), false), used_d(detections.size(), false);
  std::vector<CornerMatch> out;
  for (const CornerMatch& p : pairs) {
    if (used_t[p.truth] || used_d[p.detection]) continue;
    used_t[p.truth] = used_d[p.detection] = true;
    out.push_back(p);
  }
  std::sort(out.begin(), out.end(),
            [](const CornerMatch& a, const CornerMatch& b) { return a.truth < b.truth; });
  return out;
}

double AngleError(double a, double b) { return std::abs(std::remainder(a - b, 2 * M_PI)); }

double BandScore::Precision() const { return Ratio(matched_detections, detections); }
double BandScore::Recall() const { return Ratio(matched_truths, truths); }
double BandScore::F1() const {
  const double p = Precision(), r = Recall();
  if (std::isnan(p) || std::isnan(r)) return kNaN;
  return p + r > 0 ? 2 * p * r / (p + r) : 0;
}

CornerScorer::CornerScorer(const MatchOptions& o, std::vector<double> band_edges)
    : o_(o), edges_(std::move(band_edges)) {
  if (!o_.IsValid()) throw std::invalid_argument("corner matching: invalid options");
  if (edges_.size() < 2 || !std::is_sorted(edges_.begin(), edges_.end()) ||
      std::adjacent_find(edges_.begin(), edges_.end()) != edges_.end())
    throw std::invalid_argument("corner bands: need at least two strictly increasing edges");
  for (size_t i = 0; i + 1 < edges_.size(); ++i) {
    BandScore b;
    b.lo_m = edges_[i];
    b.hi_m = edges_[i + 1];
    bands_.push_back(b);
  }
  total_.lo_m = 0;
  total_.hi_m = o_.max_range_m;
}

std::vector<CornerMatch> CornerScorer::Add(const std::vector<EvalCorner>& truth,
                                           const std::vector<EvalCorner>& detections,
                                           const std::vector<EvalCorner>& ignore) {
  const std::vector<CornerMatch> m = MatchCorners(truth, detections, o_);
  std::vector<bool> mt(truth.size(), false), md(detections.size(), false);
  for (const CornerMatch& x : m) mt[x.truth] = md[x.detection] = true;
  std::vector<bool> skip(detections.size(), false);
  for (size_t j = 0; j < detections.size(); ++j) {
    if (md[j] || !(detections[j].Range() <= o_.max_range_m)) continue;
    const double radius = std::max(o_.min_radius_m, o_.sigma_factor * detections[j].sigma_m);
    for (const EvalCorner& a : ignore)
      if (std::hypot(a.x_m - detections[j].x_m, a.z_m - detections[j].z_m) <= radius)
        skip[j] = true;
    ignored_ += skip[j];
  }
  auto band = [&](double r) -> BandScore* {
    for (BandScore& b : bands_)
      if (r >= b.lo_m && r < b.hi_m) return &b;
    return nullptr;
  };
  for (size_t i = 0; i < truth.size(); ++i) {
    const double r = truth[i].Range();
    if (!(r <= o_.max_range_m)) continue;
    ++total_.truths;
    total_.matched_truths += mt[i];
    if (truth[i].wild1 || truth[i].wild2) ++occluded_truths_;
    if (BandScore* b = band(r)) {
      ++b->truths;
      b->matched_truths += mt[i];
    }
  }
  for (size_t j = 0; j < detections.size(); ++j) {
    const double r = detections[j].Range();
    if (!(r <= o_.max_range_m) || skip[j]) continue;
    ++total_.detections;
    total_.matched_detections += md[j];
    if (BandScore* b = band(r)) {
      ++b->detections;
      b->matched_detections += md[j];
    }
  }
  for (const CornerMatch& x : m) {
    const EvalCorner& t = truth[x.truth];
    const EvalCorner& d = detections[x.detection];
    position_errors_.push_back({t.Range(), x.distance_m});
    if (!t.wild1 && !d.wild1) angle_errors_.push_back(AngleError(t.theta1_rad, d.theta1_rad));
    if (!t.wild2 && !d.wild2) angle_errors_.push_back(AngleError(t.theta2_rad, d.theta2_rad));
    const bool right = t.wild1 == d.wild1 && t.wild2 == d.wild2;
    if (t.wild1 || t.wild2) {
      ++occluded_matched_;
      occluded_right_ += right;
    } else {
      ++two_line_matched_;
      two_line_right_ += right;
    }
  }
  return m;
}

double CornerScorer::MedianPositionError(double lo_m, double hi_m) const {
  std::vector<double> e;
  for (const auto& [r, err] : position_errors_)
    if (r >= lo_m && r < hi_m) e.push_back(err);
  return Quantile(std::move(e), 0.5);
}

double CornerScorer::MedianAngleError() const { return Quantile(angle_errors_, 0.5); }
double CornerScorer::AngleErrorQuantile(double q) const { return Quantile(angle_errors_, q); }

}  // namespace civnav::eval
