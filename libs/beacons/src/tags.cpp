#include "civnav/beacons/tags.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace civnav::beacons {

bool TagFilterSettings::IsValid(std::string* error) const {
  const auto fail = [error](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  const auto pos = [](double v) { return v > 0.0 && std::isfinite(v); };
  const auto nonneg = [](double v) { return v >= 0.0 && std::isfinite(v); };
  if (particles < 1) return fail("particles must be >= 1");
  if (!(resample_beta > 0 && resample_beta <= 1)) return fail("resample_beta must be in (0, 1]");
  if (!nonneg(walk_speed_m_s) || !pos(max_speed_m_s)) {
    return fail("walk_speed_m_s must be >= 0 and max_speed_m_s > 0");
  }
  if (!nonneg(accel_sigma_m_s2) || !nonneg(pos_sigma_m)) return fail("motion sigmas must be >= 0");
  if (!pos(max_gap_s)) return fail("max_gap_s must be > 0");
  if (!std::isfinite(range.dz_m) || !pos(range.sigma_m) || !pos(range.max_range_m) ||
      !(range.outlier_prob >= 0 && range.outlier_prob < 1)) {
    return fail("range: dz_m finite, sigma_m > 0, max_range_m > 0, outlier_prob in [0, 1)");
  }
  if (!pos(calibration.scale) || !std::isfinite(calibration.bias_m)) {
    return fail("calibration: scale > 0 and bias finite");
  }
  std::string e;
  if (!toa.IsValid(&e)) return fail("toa: " + e);
  return true;
}

// One tag's particles: position and velocity, log weights.
struct TagTracker::Filter {
  std::vector<double> x, y, vx, vy, lw;
  std::vector<double> scratch;
  std::mt19937_64 rng;
  bool initialised = false;
  int64_t last_utime = 0;
  bool seen = false;
  int lost = 0;  // consecutive epochs whose ranges the particles call outliers

  explicit Filter(uint64_t seed) : rng(seed) {}
  double Normal(double sigma) { return sigma * std::normal_distribution<double>(0.0, 1.0)(rng); }
  double Uniform() { return std::uniform_real_distribution<double>(0.0, 1.0)(rng); }
};

TagTracker::TagTracker(const TagFilterSettings& settings, const std::vector<KnownBeacon>& map)
    : settings_(settings) {
  std::string error;
  if (!settings_.IsValid(&error)) throw std::invalid_argument("TagTracker: " + error);
  settings_.toa.dz_m = settings_.range.dz_m;
  settings_.toa.sigma_m = settings_.range.sigma_m;
  SetMap(map, settings_.calibration);
}

void TagTracker::SetMap(const std::vector<KnownBeacon>& map, const RangeCalibration& calibration) {
  if (!(calibration.scale > 0 && std::isfinite(calibration.scale) &&
        std::isfinite(calibration.bias_m))) {
    throw std::invalid_argument("TagTracker: calibration: scale > 0 and bias finite");
  }
  settings_.calibration = calibration;
  usable_.clear();  // holds pointers into map_
  map_.clear();
  for (const KnownBeacon& b : map) {
    if (!(std::isfinite(b.x) && std::isfinite(b.y) && b.sxx >= 0 && b.syy >= 0 &&
          b.sxx * b.syy >= b.sxy * b.sxy)) {
      throw std::invalid_argument("TagTracker: beacon " + std::to_string(b.id) +
                                  ": invalid mean or covariance");
    }
    map_[b.id] = b;
  }
}

TagTracker::~TagTracker() = default;

std::vector<int32_t> TagTracker::Tags() const {
  std::vector<int32_t> out;
  for (const auto& [id, f] : filters_) out.push_back(id);
  return out;
}

void TagTracker::Usable(const std::vector<TagRange>& ranges, bool count) {
  usable_.clear();
  for (const TagRange& r : ranges) {
    if (!std::isfinite(r.range_m)) {
      if (count) ++counters_.nonfinite_range;
      continue;
    }
    if (r.range_m < 0.0 || r.range_m > settings_.range.max_range_m) {
      if (count) ++counters_.bad_range;
      continue;
    }
    const auto it = map_.find(r.beacon_id);
    if (it == map_.end()) {
      if (count) ++counters_.unknown_beacon;
      continue;
    }
    usable_.push_back({&it->second, r.range_m});
  }
}

bool TagTracker::Update(int32_t tag, int64_t utime, const std::vector<TagRange>& ranges,
                        TagEstimate* out) {
  std::unique_ptr<Filter>& slot = filters_[tag];
  if (!slot) {
    // Each tag's own stream, from the seed and the tag id (splitmix64 of both).
    uint64_t z = settings_.seed + 0x9e3779b97f4a7c15ULL * (static_cast<uint64_t>(tag) + 1);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    slot = std::make_unique<Filter>(z ^ (z >> 31));
  }
  Filter& f = *slot;
  if (f.seen && utime < f.last_utime) {
    ++counters_.out_of_order;
    return false;
  }
  Usable(ranges, true);
  if (usable_.empty()) {
    ++counters_.empty_epochs;
    return false;
  }
  const double dt = f.seen ? 1e-6 * static_cast<double>(utime - f.last_utime) : 0.0;
  f.seen = true;
  f.last_utime = utime;
  ++counters_.epochs;
  counters_.ranges += usable_.size();
  const RangeModel& m = settings_.range;
  const RangeCalibration& cal = settings_.calibration;
  const size_t n = static_cast<size_t>(settings_.particles);
  if (!f.initialised || dt > settings_.max_gap_s) {
    // On the rings of this epoch's ranges: particle i on the ring of beacon i mod k.
    f.x.resize(n), f.y.resize(n), f.vx.resize(n), f.vy.resize(n), f.lw.assign(n, 0.0);
    const double v0 = settings_.walk_speed_m_s / std::sqrt(2.0);
    for (size_t i = 0; i < n; ++i) {
      const auto& [b, z] = usable_[i % usable_.size()];
      const double d = (z - cal.bias_m) / cal.scale + f.Normal(m.sigma_m);
      const double r = std::sqrt(std::max(0.0, d * d - m.dz_m * m.dz_m));
      const double a = 2.0 * M_PI * f.Uniform();
      f.x[i] = b->x + r * std::cos(a) + f.Normal(std::sqrt(b->sxx));
      f.y[i] = b->y + r * std::sin(a) + f.Normal(std::sqrt(b->syy));
      f.vx[i] = f.Normal(v0);
      f.vy[i] = f.Normal(v0);
    }
    f.initialised = true;
    f.lost = 0;
    ++counters_.initialisations;
  } else if (dt > 0.0) {
    const double sv = settings_.accel_sigma_m_s2 * std::sqrt(dt);
    const double sp = settings_.pos_sigma_m * std::sqrt(dt);
    const double vmax = settings_.max_speed_m_s;
    for (size_t i = 0; i < n; ++i) {
      f.vx[i] += f.Normal(sv);
      f.vy[i] += f.Normal(sv);
      const double v = std::hypot(f.vx[i], f.vy[i]);
      if (v > vmax) {
        f.vx[i] *= vmax / v;
        f.vy[i] *= vmax / v;
      }
      f.x[i] += f.vx[i] * dt + f.Normal(sp);
      f.y[i] += f.vy[i] * dt + f.Normal(sp);
    }
  }
  // Weights: the heavy-tailed range model, the beacon's covariance folded into Z.
  const double s2 = m.sigma_m * m.sigma_m;
  double hi = -std::numeric_limits<double>::infinity();
  f.scratch.assign(usable_.size(), 0.0);  // inlier probability of each range, summed over particles
  for (size_t i = 0; i < n; ++i) {
    double lw = 0.0;
    for (size_t j = 0; j < usable_.size(); ++j) {
      const KnownBeacon& b = *usable_[j].first;
      const double dx = b.x - f.x[i], dy = b.y - f.y[i];
      const double d = std::sqrt(dx * dx + dy * dy + m.dz_m * m.dz_m);
      const double hx = d > 1e-9 ? cal.scale * dx / d : 0.0;
      const double hy = d > 1e-9 ? cal.scale * dy / d : 0.0;
      const double Z = hx * hx * b.sxx + 2.0 * hx * hy * b.sxy + hy * hy * b.syy + s2;
      double inlier = 0.0;
      lw += RangeLogLikelihood(usable_[j].second - (cal.scale * d + cal.bias_m), Z, m, &inlier);
      f.scratch[j] += inlier;
    }
    f.lw[i] += lw;
    if (std::isfinite(f.lw[i])) hi = std::max(hi, f.lw[i]);
  }
  if (!std::isfinite(hi)) {  // nothing explains the ranges: start over at the next epoch
    f.initialised = false;
    return false;
  }
  size_t judged_out = 0;
  for (double s : f.scratch) judged_out += s < 0.5 * static_cast<double>(n) ? 1 : 0;
  counters_.outliers += judged_out;
  f.lost = usable_.size() >= 2 && 2 * judged_out > usable_.size() ? f.lost + 1 : 0;
  // Normalise; N_eff; estimate; resample.
  double sum = 0.0;
  for (double& lw : f.lw) {
    lw = std::isfinite(lw) ? std::max(lw - hi, -700.0) : -700.0;
    sum += std::exp(lw);
  }
  double sum2 = 0.0, mx = 0.0, my = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double w = std::exp(f.lw[i]) / sum;
    sum2 += w * w;
    mx += w * f.x[i];
    my += w * f.y[i];
  }
  double cxx = 0.0, cxy = 0.0, cyy = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double w = std::exp(f.lw[i]) / sum;
    cxx += w * (f.x[i] - mx) * (f.x[i] - mx);
    cxy += w * (f.x[i] - mx) * (f.y[i] - my);
    cyy += w * (f.y[i] - my) * (f.y[i] - my);
  }
  if (1.0 / sum2 < settings_.resample_beta * static_cast<double>(n)) {
    // Systematic: one uniform offset, n evenly spaced pointers into the cumulative weights.
    std::vector<double> nx(n), ny(n), nvx(n), nvy(n);
    const double step = sum / static_cast<double>(n);
    double u = step * f.Uniform(), c = std::exp(f.lw[0]);
    size_t k = 0;
    for (size_t i = 0; i < n; ++i, u += step) {
      while (u > c && k + 1 < n) c += std::exp(f.lw[++k]);
      nx[i] = f.x[k], ny[i] = f.y[k], nvx[i] = f.vx[k], nvy[i] = f.vy[k];
    }
    f.x.swap(nx), f.y.swap(ny), f.vx.swap(nvx), f.vy.swap(nvy);
    f.lw.assign(n, 0.0);
    ++counters_.resamplings;
  }
  if (f.lost >= 3) f.initialised = false;  // lost: re-initialised on the rings next epoch
  if (!(std::isfinite(mx) && std::isfinite(my) && std::isfinite(cxx) && std::isfinite(cyy) &&
        std::isfinite(cxy))) {
    f.initialised = false;
    return false;
  }
  out->utime = utime;
  out->tag = tag;
  out->x = mx, out->y = my;
  out->sxx = cxx, out->sxy = cxy, out->syy = cyy;
  return true;
}

bool TagTracker::Trilaterate(int32_t tag, int64_t utime, const std::vector<TagRange>& ranges,
                             TagEstimate* out) {
  Usable(ranges, false);
  std::vector<RangeSample> samples;
  const RangeCalibration& cal = settings_.calibration;
  for (const auto& [b, z] : usable_) samples.push_back({b->x, b->y, (z - cal.bias_m) / cal.scale});
  const TrilaterationResult r = beacons::Trilaterate(samples, settings_.toa);
  if (r.status != TrilaterationStatus::kUnique) {
    ++counters_.toa_failed;
    return false;
  }
  ++counters_.toa_fixes;
  const BeaconHypothesis& h = r.hypotheses[0];
  out->utime = utime;
  out->tag = tag;
  out->x = h.x, out->y = h.y;
  out->sxx = h.sxx, out->sxy = h.sxy, out->syy = h.syy;
  return true;
}

}  // namespace civnav::beacons
