#include "civnav/beacons/ekf_slam.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <stdexcept>

namespace civnav::beacons {

namespace {

// State layout: the pose, then the calibration, then two entries per beacon.
constexpr size_t kX = 0, kY = 1, kTheta = 2, kScale = 3, kBias = 4, kBeacons = 5;

bool AllFinite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double d) { return std::isfinite(d); });
}

}  // namespace

/// Per-ID state: gathering ranges in the odometry frame until trilaterated, then its state index.
struct EkfSlam::Track {
  std::deque<RangeSample> samples;
  size_t index = 0;  ///< 0: not in the state yet
  uint64_t ranges = 0;
};

bool EkfSlamSettings::IsValid(std::string* error) const {
  if (!shared.IsValid(error)) return false;
  if (!(gate_chi2 > 0.0) || !std::isfinite(gate_chi2)) {
    *error = "[ekf] gate_chi2 = " + std::to_string(gate_chi2) + ": must be positive and finite";
    return false;
  }
  if (max_beacons < 1) {
    *error = "[ekf] max_beacons = " + std::to_string(max_beacons) + ": must be at least 1";
    return false;
  }
  return true;
}

EkfSlamSettings LoadEkfSlamSettings(const Config& c) {
  EkfSlamSettings s;
  s.shared = LoadBeaconSlamSettings(c);
  s.gate_chi2 = c.GetDoubleOr("ekf", "gate_chi2", s.gate_chi2, Bounds::Positive());
  s.max_beacons = static_cast<int>(c.GetIntOr("ekf", "max_beacons", s.max_beacons, 1, 100000));
  return s;
}

EkfSlam::EkfSlam(const EkfSlamSettings& settings) : settings_(settings) {
  std::string error;
  if (!settings_.IsValid(&error)) throw std::invalid_argument("EkfSlam: " + error);
  x_.assign(kBeacons, 0.0);
  P_.assign(kBeacons * kBeacons, 0.0);
  x_[kScale] = 1.0;
  const CalibrationModel& cal = settings_.shared.calibration;
  if (cal.enabled) {
    P(kScale, kScale) = cal.scale_prior_sigma * cal.scale_prior_sigma;
    P(kBias, kBias) = cal.bias_prior_sigma_m * cal.bias_prior_sigma_m;
  }
  path_.push_back(Pose2{});
  times_.push_back(0);
}

EkfSlam::~EkfSlam() = default;

void EkfSlam::SetInitialPose(const Pose2& p, int64_t utime,
                             const std::array<double, 9>& /*unused*/) {
  x_[kX] = p.x;
  x_[kY] = p.y;
  x_[kTheta] = p.theta;
  odom_ = p;
  path_.assign(1, p);
  times_.assign(1, utime);
}

bool EkfSlam::Odometry(int64_t utime, double dx, double dy, double dtheta,
                       const std::array<double, 9>& /*covariance: the settings' model is used*/) {
  if (!(std::isfinite(dx) && std::isfinite(dy) && std::isfinite(dtheta))) {
    ++counters_.nonfinite_odometry;
    return false;
  }
  const MotionNoise& m = settings_.shared.motion;
  const double d = std::hypot(dx, dy);
  if (d > m.max_step_m || std::fabs(dtheta) > m.max_step_rad) {
    ++counters_.odometry_jump;
    return false;
  }
  ++counters_.odometry;
  ++counters_.steps;
  odom_ = ComposeIncrement(odom_, dx, dy, dtheta);
  const double th = x_[kTheta], c = std::cos(th), s = std::sin(th);
  x_[kX] += c * dx - s * dy;
  x_[kY] += s * dx + c * dy;
  x_[kTheta] = std::remainder(th + dtheta, 2.0 * M_PI);
  // F = d(pose')/d(pose): identity but for the heading column; G = d(pose')/d(increment).
  const double f02 = -s * dx - c * dy, f12 = c * dx - s * dy;
  const size_t n = x_.size();
  // Rows of the pose against every other state: P_rj <- F P_rj.
  for (size_t j = 0; j < n; ++j) {
    P(kX, j) += f02 * P(kTheta, j);
    P(kY, j) += f12 * P(kTheta, j);
  }
  for (size_t i = 0; i < n; ++i) {
    P(i, kX) += f02 * P(i, kTheta);
    P(i, kY) += f12 * P(i, kTheta);
  }
  // + G Q G^T with Q = diag(sxy^2, sxy^2, sth^2): G's translation block is a rotation.
  const double sxy = m.sigma_xy_m + m.sigma_xy_per_m * d;
  const double sth =
      m.sigma_theta_rad + m.sigma_theta_per_rad * std::fabs(dtheta) + m.sigma_theta_per_m * d;
  P(kX, kX) += sxy * sxy;
  P(kY, kY) += sxy * sxy;
  P(kTheta, kTheta) += sth * sth;
  path_.push_back(BestPose());
  times_.push_back(utime);
  return true;
}

int EkfSlam::Ranges(int64_t utime, const std::vector<RangeReading>& ranges, double /*sigma_m*/) {
  (void)utime;
  const BeaconSlamSettings& s = settings_.shared;
  int used = 0;
  for (const RangeReading& r : ranges) {
    if (!std::isfinite(r.range_m)) {
      ++counters_.nonfinite_range;
      continue;
    }
    if (r.range_m < 0.0 || r.range_m > s.range.max_range_m) {
      ++counters_.bad_range;
      continue;
    }
    auto it = tracks_.find(r.beacon_id);
    if (it == tracks_.end()) {
      if (!s.new_beacons) {
        ++counters_.unknown_beacon;
        continue;
      }
      it = tracks_.emplace(r.beacon_id, std::make_unique<Track>()).first;
    }
    Track& t = *it->second;
    ++counters_.ranges;
    ++t.ranges;
    ++used;
    if (t.index != 0) {
      Update(t.index, r.range_m, s.range.sigma_m);
      continue;
    }
    // Gathering: the range corrected by the current calibration, at the odometry position.
    const double scale = x_[kScale];
    t.samples.push_back({odom_.x, odom_.y, (r.range_m - x_[kBias]) / scale});
    while (t.samples.size() > static_cast<size_t>(s.init_max_samples)) t.samples.pop_front();
    if (t.samples.size() < static_cast<size_t>(s.init.min_samples)) continue;
    if ((x_.size() - kBeacons) / 2 >= static_cast<size_t>(settings_.max_beacons)) continue;
    TrilaterationOptions o = s.init;
    o.dz_m = s.range.dz_m;
    o.sigma_m = s.range.sigma_m;
    const TrilaterationResult fit =
        Trilaterate(std::vector<RangeSample>(t.samples.begin(), t.samples.end()), o);
    if (fit.status == TrilaterationStatus::kUnique && Initialise(t, fit.hypotheses[0])) {
      ++counters_.beacons_initialised;
      t.samples.clear();
    }
  }
  if (used > 0) path_.back() = BestPose();
  return used;
}

bool EkfSlam::Initialise(Track& t, const BeaconHypothesis& h) {
  // The beacon relative to the current odometry pose, placed from the current estimated pose:
  // b = p + R(theta - theta_odo) (b_odo - p_odo).
  const double phi = x_[kTheta] - odom_.theta, c = std::cos(phi), s = std::sin(phi);
  const double vx = h.x - odom_.x, vy = h.y - odom_.y;
  const double bx = x_[kX] + c * vx - s * vy, by = x_[kY] + s * vx + c * vy;
  // d b / d(x, y, theta) = [I, (-s vx - c vy, c vx - s vy)].
  const double jx = -s * vx - c * vy, jy = c * vx - s * vy;
  const size_t n = x_.size(), m = n + 2;
  std::vector<double> Q(m * m, 0.0);
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < n; ++j) Q[i * m + j] = P(i, j);
  }
  for (size_t j = 0; j < n; ++j) {
    const double px = P(kX, j) + jx * P(kTheta, j);
    const double py = P(kY, j) + jy * P(kTheta, j);
    Q[n * m + j] = Q[j * m + n] = px;
    Q[(n + 1) * m + j] = Q[j * m + n + 1] = py;
  }
  // J P_rr J^T + R Sigma_fit R^T + floor^2 I.
  const double a[2][3] = {{1.0, 0.0, jx}, {0.0, 1.0, jy}};
  double B[2][2] = {{0, 0}, {0, 0}};
  for (int r = 0; r < 2; ++r) {
    for (int q = 0; q < 2; ++q) {
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) B[r][q] += a[r][i] * P(i, j) * a[q][j];
      }
    }
  }
  const double sxx = h.sxx, sxy = h.sxy, syy = h.syy;
  const double rxx = c * c * sxx - 2 * c * s * sxy + s * s * syy;
  const double ryy = s * s * sxx + 2 * c * s * sxy + c * c * syy;
  const double rxy = c * s * (sxx - syy) + (c * c - s * s) * sxy;
  const double floor2 = settings_.shared.init_sigma_floor_m * settings_.shared.init_sigma_floor_m;
  Q[n * m + n] = B[0][0] + rxx + floor2;
  Q[n * m + n + 1] = Q[(n + 1) * m + n] = B[0][1] + rxy;
  Q[(n + 1) * m + n + 1] = B[1][1] + ryy + floor2;
  if (!(std::isfinite(bx) && std::isfinite(by) && AllFinite(Q))) {
    ++failed_;
    last_failure_ = "beacon initialisation not finite";
    return false;
  }
  x_.push_back(bx);
  x_.push_back(by);
  P_ = std::move(Q);
  t.index = n;
  return true;
}

bool EkfSlam::Update(size_t k, double z, double sigma) {
  const size_t n = x_.size();
  const double dx = x_[k] - x_[kX], dy = x_[k + 1] - x_[kY];
  const double dz = settings_.shared.range.dz_m;
  const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
  if (!(r > 1e-9) || !std::isfinite(r)) {
    ++failed_;
    last_failure_ = "range update: robot on the beacon";
    return false;
  }
  const double scale = x_[kScale], bias = x_[kBias];
  const double nu = z - (scale * r + bias);
  // H: nonzero at x, y, scale, bias and the beacon's two entries.
  const std::array<size_t, 6> idx = {kX, kY, kScale, kBias, k, k + 1};
  const std::array<double, 6> h = {-scale * dx / r, -scale * dy / r, r, 1.0,
                                   scale * dx / r,  scale * dy / r};
  pht_.assign(n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    double v = 0.0;
    for (size_t q = 0; q < idx.size(); ++q) v += P(i, idx[q]) * h[q];
    pht_[i] = v;
  }
  double S = sigma * sigma;
  for (size_t q = 0; q < idx.size(); ++q) S += h[q] * pht_[idx[q]];
  if (!(S > 0.0) || !std::isfinite(S) || !std::isfinite(nu)) {
    ++failed_;
    last_failure_ = "range update: innovation variance not positive";
    return false;
  }
  if (nu * nu / S > settings_.gate_chi2) {
    ++gated_;
    ++counters_.outliers;
    return false;
  }
  backup_x_ = x_;
  backup_P_ = P_;
  for (size_t i = 0; i < n; ++i) x_[i] += pht_[i] / S * nu;
  for (size_t i = 0; i < n; ++i) {
    const double ki = pht_[i] / S;
    for (size_t j = 0; j < n; ++j) P(i, j) -= ki * pht_[j];
  }
  x_[kTheta] = std::remainder(x_[kTheta], 2.0 * M_PI);
  // The calibration's random walk, per range update.
  const CalibrationModel& cal = settings_.shared.calibration;
  if (cal.enabled) {
    P(kScale, kScale) += cal.scale_walk_sigma * cal.scale_walk_sigma;
    P(kBias, kBias) += cal.bias_walk_sigma_m * cal.bias_walk_sigma_m;
  }
  bool ok = AllFinite(x_) && AllFinite(P_) && x_[kScale] > 0.0;
  for (size_t i = 0; ok && i < n; ++i) ok = P(i, i) >= 0.0;
  if (!ok) {
    x_.swap(backup_x_);
    P_.swap(backup_P_);
    ++failed_;
    last_failure_ = "range update: result not finite or a variance negative (undone)";
    return false;
  }
  return true;
}

std::vector<std::pair<std::string, uint64_t>> EkfSlam::Extra() const {
  return {{"ekf_gated", gated_},
          {"ekf_failed_updates", failed_},
          {"ekf_state_size", static_cast<uint64_t>(x_.size())}};
}

Pose2 EkfSlam::BestPose() const { return Pose2{x_[kX], x_[kY], x_[kTheta]}; }

std::array<double, 9> EkfSlam::PoseCovariance() const {
  std::array<double, 9> c{};
  for (size_t i = 0; i < 3; ++i) {
    for (size_t j = 0; j < 3; ++j) c[3 * i + j] = 0.5 * (P(i, j) + P(j, i));
  }
  return c;
}

RangeCalibration EkfSlam::MeanCalibration() const {
  RangeCalibration c;
  c.scale = x_[kScale];
  c.bias_m = x_[kBias];
  c.s_ss = P(kScale, kScale);
  c.s_sb = P(kScale, kBias);
  c.s_bb = P(kBias, kBias);
  return c;
}

std::vector<BeaconEstimate> EkfSlam::Map() const {
  std::vector<BeaconEstimate> out;
  for (const auto& [id, t] : tracks_) {
    BeaconEstimate e;
    e.id = id;
    e.ranges = t->ranges;
    if (t->index != 0) {
      const size_t k = t->index;
      e.x = x_[k];
      e.y = x_[k + 1];
      e.sxx = P(k, k);
      e.sxy = 0.5 * (P(k, k + 1) + P(k + 1, k));
      e.syy = P(k + 1, k + 1);
      const double tr = 0.5 * (e.sxx + e.syy);
      const double largest =
          tr + std::sqrt(std::max(0.0, 0.25 * (e.sxx - e.syy) * (e.sxx - e.syy) + e.sxy * e.sxy));
      const double lim = settings_.shared.converged_sigma_m;
      e.state = largest <= lim * lim ? BeaconState::kConverged : BeaconState::kTracking;
    }
    out.push_back(e);
  }
  return out;
}

}  // namespace civnav::beacons
