#include "civnav/eval/stripes.h"

#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace civnav::eval {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

double PixelIntegratedCentreCrb(double amplitude, double sigma_px, double noise_sigma) {
  if (!(amplitude > 0) || !(sigma_px > 0) || !(noise_sigma > 0))
    throw std::invalid_argument("PixelIntegratedCentreCrb: amplitude, sigma, noise must be > 0");
  const int phases = 100;
  const int reach = static_cast<int>(std::ceil(8 * sigma_px)) + 2;
  double sum_var = 0;
  for (int i = 0; i < phases; ++i) {
    const double c = (i + 0.5) / phases;
    double fisher = 0;
    for (int v = -reach; v <= reach; ++v) {
      const double a = (v - 0.5 - c) / sigma_px, b = (v + 0.5 - c) / sigma_px;
      const double g = amplitude * (std::exp(-0.5 * a * a) - std::exp(-0.5 * b * b));
      fisher += g * g;
    }
    sum_var += noise_sigma * noise_sigma / fisher;
  }
  return std::sqrt(sum_var / phases);
}

double ResolutionBin::RmsM() const { return n ? std::sqrt(sum2_m2 / n) : kNaN; }
double ResolutionBin::RmsOverR() const { return n ? std::sqrt(sum2_over_r / n) : kNaN; }

double StripeScore::CleanRms() const { return clean ? std::sqrt(clean_sum2 / clean) : kNaN; }
double StripeScore::CleanCrb() const { return clean ? std::sqrt(clean_crb2 / clean) : kNaN; }
double StripeScore::RightRms() const { return right ? std::sqrt(right_sum2 / right) : kNaN; }
double StripeScore::RightRegionShare() const {
  return reflection_columns ? static_cast<double>(reflection_right) / reflection_columns : kNaN;
}
double StripeScore::Coverage() const {
  return truth_columns ? static_cast<double>(covered) / truth_columns : kNaN;
}

StripeScorer::StripeScorer(StripeOptions o) : o_(std::move(o)) {
  const auto& e = o_.resolution_edges_m;
  for (size_t i = 0; i < e.size(); ++i)
    s_.bins.push_back(
        {e[i], i + 1 < e.size() ? e[i + 1] : std::numeric_limits<double>::infinity()});
}

std::vector<StripeMatch> StripeScorer::Add(const StripeTruthFrame& truth,
                                           const std::vector<StripeDetection>& detections) {
  const int w = static_cast<int>(truth.size());
  ++s_.frames;
  s_.columns += truth.size();
  for (const auto& t : truth) {
    if (!t) continue;
    ++s_.truth_columns;
    s_.reflection_columns += t->reflection;
  }
  std::vector<StripeMatch> out;
  std::vector<int> best(truth.size(), 0);  // per column: 1 right detection, -1 only wrong ones
  for (const StripeDetection& d : detections) {
    ++s_.detections;
    StripeMatch m;
    if (!(d.u_px >= 0 && d.u_px <= w - 1)) {  // outside the image (or NaN): no truth there
      ++s_.without_truth;
      out.push_back(m);
      continue;
    }
    m.column = static_cast<int>(std::lround(d.u_px));
    const int k = static_cast<int>(std::floor(d.u_px));
    const double a = d.u_px - k;
    const bool inside = m.column >= 0 && m.column < w && k >= 0 && k < w;
    const bool both = inside && truth[k] && (a == 0 || (k + 1 < w && truth[k + 1]));
    if (!both) {
      ++s_.without_truth;
      out.push_back(m);
      continue;
    }
    m.has_truth = true;
    const StripeTruth& t0 = *truth[k];
    const StripeTruth& t1 = a == 0 ? t0 : *truth[k + 1];
    auto lerp = [a](double x0, double x1) { return (1 - a) * x0 + a * x1; };
    const StripeTruth& near = *truth[m.column];
    m.error_px = d.v_px - lerp(t0.v_px, t1.v_px);
    m.resolution_m = lerp(t0.resolution_m, t1.resolution_m);
    m.profile_error_m = std::hypot(d.x_m - lerp(t0.x_m, t1.x_m), d.z_m - lerp(t0.z_m, t1.z_m));
    m.right = std::abs(m.error_px) <= o_.same_region_px;
    m.reflection = near.reflection;
    int& b = best[m.column];
    if (m.right) {
      ++s_.right;
      s_.right_sum2 += m.error_px * m.error_px;
      if (!m.reflection) {
        ++s_.clean;
        s_.clean_sum2 += m.error_px * m.error_px;
        s_.clean_crb2 += near.crb_px * near.crb_px;
      }
      for (ResolutionBin& bin : s_.bins)
        if (m.resolution_m >= bin.lo_m && m.resolution_m < bin.hi_m) {
          ++bin.n;
          bin.sum2_m2 += m.profile_error_m * m.profile_error_m;
          if (m.resolution_m > 0)
            bin.sum2_over_r += std::pow(m.profile_error_m / m.resolution_m, 2);
        }
      b = 1;
    } else {
      ++s_.wrong;
      if (b == 0) b = -1;
    }
    out.push_back(m);
  }
  for (int u = 0; u < w; ++u) {
    if (!truth[u]) continue;
    s_.covered += best[u] == 1;
    if (truth[u]->reflection) {
      s_.reflection_right += best[u] == 1;
      s_.reflection_wrong += best[u] == -1;
    }
  }
  return out;
}

double TwoPathScore::Rms() const { return same ? std::sqrt(sum2 / same) : kNaN; }

void TwoPathScore::Add(const std::vector<StripeDetection>& fast,
                       const std::vector<StripeDetection>& second, double same_region_px) {
  constexpr double kMaxColumn = 1e9;  // beyond any image: unpaired, not converted
  std::map<long, double> rows;        // integer column -> row
  for (const StripeDetection& d : fast)
    if (std::abs(d.u_px) < kMaxColumn) rows[std::lround(d.u_px)] = d.v_px;
  for (const StripeDetection& d : second) {
    if (!(std::abs(d.u_px) < kMaxColumn)) {
      ++unpaired;
      continue;
    }
    const long k = static_cast<long>(std::floor(d.u_px));
    const double a = d.u_px - static_cast<double>(k);
    const auto i0 = rows.find(k);
    const auto i1 = a == 0 ? i0 : rows.find(k + 1);
    if (i0 == rows.end() || i1 == rows.end()) {
      ++unpaired;
      continue;
    }
    const double dv = d.v_px - ((1 - a) * i0->second + a * i1->second);
    if (std::abs(dv) <= same_region_px) {
      ++same;
      sum2 += dv * dv;
    } else {
      ++other;
    }
  }
}

}  // namespace civnav::eval
