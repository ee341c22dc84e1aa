#include "civnav/beacons/range_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace civnav::beacons {

RangePrediction PredictRange(const Pose2& robot, double bx, double by, const RangeModel& m,
                             const RangeCalibration& cal) {
  const double dx = bx - robot.x;
  const double dy = by - robot.y;
  const double d = std::sqrt(dx * dx + dy * dy + m.dz_m * m.dz_m);
  RangePrediction p;
  p.range_m = cal.scale * d + cal.bias_m;
  if (d > 1e-9) {
    p.dh_dx = cal.scale * dx / d;
    p.dh_dy = cal.scale * dy / d;
  }
  return p;
}

double RangeLogLikelihood(double nu, double Z, const RangeModel& m, double* inlier_prob) {
  const double log_gauss = -0.5 * (std::log(2.0 * M_PI * Z) + nu * nu / Z);
  const double log_in = std::log1p(-m.outlier_prob) + log_gauss;
  if (m.outlier_prob > 0.0) {
    const double log_out = std::log(m.outlier_prob / m.max_range_m);
    const double hi = std::max(log_in, log_out);
    const double ll = hi + std::log(std::exp(log_in - hi) + std::exp(log_out - hi));
    *inlier_prob = std::exp(log_in - ll);
    return ll;
  }
  *inlier_prob = 1.0;
  return log_in;
}

RangeUpdate UpdateBeacon(Beacon& b, const Pose2& robot, double z_m, const RangeModel& m,
                         RangeCalibration& cal) {
  RangeUpdate u;
  const RangePrediction p = PredictRange(robot, b.x, b.y, m, cal);
  const double hx = p.dh_dx, hy = p.dh_dy;
  // P H^T
  const double phx = b.sxx * hx + b.sxy * hy;
  const double phy = b.sxy * hx + b.syy * hy;
  // Calibration part: H_c = [d, 1] with d the geometric distance; P_c H_c^T.
  const double d = cal.scale != 0.0 ? (p.range_m - cal.bias_m) / cal.scale : 0.0;
  const double pcs = cal.s_ss * d + cal.s_sb;
  const double pcb = cal.s_sb * d + cal.s_bb;
  const double Z = hx * phx + hy * phy + d * pcs + pcb + m.sigma_m * m.sigma_m;
  const double nu = z_m - p.range_m;
  u.innovation_m = nu;
  u.innovation_var = Z;
  u.log_likelihood = RangeLogLikelihood(nu, Z, m, &u.inlier_prob);
  if (!std::isfinite(u.log_likelihood) || !(Z > 0.0)) {
    u.log_likelihood = -std::numeric_limits<double>::infinity();
    u.inlier_prob = 0.0;
    return u;
  }
  if (u.inlier_prob < 0.5) return u;
  const double kx = phx / Z, ky = phy / Z;
  const double nx = b.x + kx * nu, ny = b.y + ky * nu;
  // Joseph-free form P - K Z K^T, symmetric by construction.
  const double sxx = b.sxx - kx * kx * Z;
  const double sxy = b.sxy - kx * ky * Z;
  const double syy = b.syy - ky * ky * Z;
  if (!(std::isfinite(nx) && std::isfinite(ny) && sxx > 0.0 && syy > 0.0 &&
        sxx * syy - sxy * sxy > 0.0)) {
    return u;
  }
  if (cal.s_ss > 0.0 || cal.s_bb > 0.0) {
    const double ks = pcs / Z, kb = pcb / Z;
    const double c_ss = cal.s_ss - ks * ks * Z, c_sb = cal.s_sb - ks * kb * Z;
    const double c_bb = cal.s_bb - kb * kb * Z;
    if (std::isfinite(ks) && std::isfinite(kb) && c_ss >= 0.0 && c_bb >= 0.0 &&
        c_ss * c_bb - c_sb * c_sb >= 0.0) {
      cal.scale += ks * nu;
      cal.bias_m += kb * nu;
      cal.s_ss = c_ss, cal.s_sb = c_sb, cal.s_bb = c_bb;
    }
  }
  b.x = nx;
  b.y = ny;
  b.sxx = sxx;
  b.sxy = sxy;
  b.syy = syy;
  ++b.updates;
  u.applied = true;
  return u;
}

RangeNoise::RangeNoise(double prior_sigma_m, double prior_ranges, double memory, double min_m,
                       double max_m)
    : memory_(static_cast<size_t>(std::max(memory, 1.0))),
      prior_(static_cast<size_t>(std::max(prior_ranges, 1.0))),
      min_(min_m),
      max_(max_m),
      sigma_(std::clamp(prior_sigma_m, min_m, max_m)) {}

void RangeNoise::Add(double a) {
  if (!(std::isfinite(a) && a >= 0.0)) return;
  if (window_.size() < memory_) {
    window_.push_back(a);
  } else {
    window_[next_] = a;
    next_ = (next_ + 1) % memory_;
  }
  if (window_.size() < prior_) return;
  scratch_ = window_;
  const auto mid = scratch_.begin() + static_cast<std::ptrdiff_t>(scratch_.size() / 2);
  std::nth_element(scratch_.begin(), mid, scratch_.end());
  sigma_ = std::clamp(1.4826 * *mid, min_, max_);
}

}  // namespace civnav::beacons
