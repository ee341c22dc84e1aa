#include "civnav/sim/beacons_sim.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace civnav::sim {

namespace {

struct Point {
  double x, y;
};

// A path of straight segments driven back and forth at constant speed.
class Polyline {
 public:
  explicit Polyline(std::vector<Point> p) : p_(std::move(p)) {
    cum_.push_back(0);
    for (size_t i = 1; i < p_.size(); ++i) {
      cum_.push_back(cum_.back() + std::hypot(p_[i].x - p_[i - 1].x, p_[i].y - p_[i - 1].y));
    }
  }
  double length() const { return cum_.back(); }
  // Position and heading at arc length s (back and forth: s folds into [0, length]).
  SimPose At(double s) const {
    const double len = length();
    bool backwards = false;
    if (len > 0) {
      s = std::fmod(s, 2 * len);
      if (s > len) {
        s = 2 * len - s;
        backwards = true;
      }
    }
    size_t i = 1;
    while (i + 1 < p_.size() && cum_[i] < s) ++i;
    const double seg = cum_[i] - cum_[i - 1];
    const double f = seg > 0 ? (s - cum_[i - 1]) / seg : 0;
    SimPose out;
    out.x_m = p_[i - 1].x + f * (p_[i].x - p_[i - 1].x);
    out.y_m = p_[i - 1].y + f * (p_[i].y - p_[i - 1].y);
    out.theta_rad = std::atan2(p_[i].y - p_[i - 1].y, p_[i].x - p_[i - 1].x);
    if (backwards) out.theta_rad = std::remainder(out.theta_rad + M_PI, 2 * M_PI);
    return out;
  }

 private:
  std::vector<Point> p_;
  std::vector<double> cum_;
};

Polyline LawnMower(const BeaconScenario& s) {
  std::vector<Point> p;
  const double x0 = s.margin_m, x1 = s.area_x_m - s.margin_m;
  bool right = true;
  for (double y = s.margin_m; y <= s.area_y_m - s.margin_m + 1e-9; y += s.lane_spacing_m) {
    p.push_back({right ? x0 : x1, y});
    p.push_back({right ? x1 : x0, y});
    right = !right;
  }
  return Polyline(p);
}

double Wrap(double a) { return std::remainder(a, 2 * M_PI); }

int64_t Utime(const BeaconScenario& s, double t) {
  return s.start_utime + static_cast<int64_t>(std::llround(t * 1e6));
}

}  // namespace

bool BeaconScenario::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!(duration_s > 0)) return fail("duration_s must be > 0");
  if (!(area_x_m > 2 * margin_m) || !(area_y_m > 2 * margin_m) || !(margin_m >= 0)) {
    return fail("area_x_m and area_y_m must exceed twice margin_m (>= 0)");
  }
  if (beacon_count < 1 || beacon_count > 1000000) return fail("beacon_count must be in [1, 1e6]");
  if (!(speed_m_s > 0) || !(lane_spacing_m > 0)) return fail("speed_m_s and lane_spacing_m > 0");
  if (!(odometry_rate_hz > 0) || !(range_rate_hz > 0) || !(tag_rate_hz > 0)) {
    return fail("odometry_rate_hz, range_rate_hz and tag_rate_hz must be > 0");
  }
  if (!(max_range_m > 0) || !(range_sigma_m >= 0) || !(range_scale > 0) ||
      !std::isfinite(range_bias_m) || !std::isfinite(beacon_z_m)) {
    return fail("max_range_m > 0, range_sigma_m >= 0, range_scale > 0, finite bias and height");
  }
  if (!(nlos_probability >= 0 && nlos_probability <= 1) ||
      !(dropout_probability >= 0 && dropout_probability <= 1)) {
    return fail("nlos_probability and dropout_probability must be in [0, 1]");
  }
  if (!(nlos_max_excess_m > 0)) return fail("nlos_max_excess_m must be > 0");
  if (walkers < 0 || walkers > 10000 || !(walker_speed_m_s > 0)) {
    return fail("walkers in [0, 10000], walker_speed_m_s > 0");
  }
  std::string e;
  if (!odometry.IsValid(&e)) return fail("odometry: " + e);
  return true;
}

BeaconSimulation SimulateBeacons(const BeaconScenario& s) {
  std::string error;
  if (!s.IsValid(&error)) throw std::invalid_argument("BeaconScenario: " + error);
  std::mt19937_64 rng(s.seed * 0x9E3779B97F4A7C15ull + 1);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  BeaconSimulation out;
  for (int i = 0; i < s.beacon_count; ++i) {
    out.beacons.push_back(
        {s.first_beacon_id + i, s.area_x_m * u01(rng), s.area_y_m * u01(rng), s.beacon_z_m});
  }

  // One radio's ranging epoch at (x, y).
  auto range_epoch = [&](int64_t utime, int32_t tag, double x, double y) {
    SimRanges m;
    m.utime = utime;
    m.tag_id = tag;
    std::vector<const SimBeacon*> in_range;
    for (const auto& b : out.beacons) {
      const double d =
          std::sqrt((b.x_m - x) * (b.x_m - x) + (b.y_m - y) * (b.y_m - y) + b.z_m * b.z_m);
      if (d <= s.max_range_m) in_range.push_back(&b);
    }
    if (s.one_beacon_per_epoch && !in_range.empty()) {
      const size_t k =
          std::min(in_range.size() - 1,
                   static_cast<size_t>(u01(rng) * static_cast<double>(in_range.size())));
      in_range = {in_range[k]};
    }
    for (const SimBeacon* b : in_range) {
      const double d =
          std::sqrt((b->x_m - x) * (b->x_m - x) + (b->y_m - y) * (b->y_m - y) + b->z_m * b->z_m);
      const double drop = u01(rng);
      const double nlos = u01(rng);
      const double excess = s.nlos_max_excess_m * (1.0 - u01(rng));  // (0, max]
      const double noise = s.range_sigma_m * normal(rng);
      if (drop < s.dropout_probability) continue;
      SimRange r;
      r.beacon_id = b->id;
      r.nlos = nlos < s.nlos_probability;
      r.range_m = std::max(0.0, s.range_scale * d + s.range_bias_m + noise + (r.nlos ? excess : 0));
      m.ranges.push_back(r);
    }
    if (!m.ranges.empty()) out.ranges.push_back(std::move(m));
  };

  // The robot.
  const Polyline path = LawnMower(s);
  OdometryDegrader degrader(s.odometry);
  const double odo_dt = 1.0 / s.odometry_rate_hz;
  const double range_dt = 1.0 / s.range_rate_hz;
  out.start = path.At(0);
  out.start.utime = Utime(s, 0);
  SimPose prev = out.start;
  double next_range = range_dt;
  const auto steps = static_cast<int64_t>(std::floor(s.duration_s / odo_dt));
  for (int64_t k = 1; k <= steps; ++k) {
    const double t = static_cast<double>(k) * odo_dt;
    SimPose p = path.At(s.speed_m_s * t);
    p.utime = Utime(s, t);
    const double c = std::cos(prev.theta_rad), sn = std::sin(prev.theta_rad);
    const double dx = p.x_m - prev.x_m, dy = p.y_m - prev.y_m;
    const OdometryIncrement exact{c * dx + sn * dy, -sn * dx + c * dy,
                                  Wrap(p.theta_rad - prev.theta_rad)};
    out.odometry.push_back({p.utime, degrader.Degrade(exact, odo_dt), p});
    prev = p;
    while (next_range <= t + 1e-9) {
      const SimPose r = path.At(s.speed_m_s * next_range);
      range_epoch(Utime(s, next_range), -1, r.x_m, r.y_m);
      next_range += range_dt;
    }
  }

  // The walkers, each between random waypoints.
  const double tag_dt = 1.0 / s.tag_rate_hz;
  for (int w = 0; w < s.walkers; ++w) {
    Point at{s.area_x_m * u01(rng), s.area_y_m * u01(rng)};
    Point to{s.area_x_m * u01(rng), s.area_y_m * u01(rng)};
    for (double t = tag_dt; t <= s.duration_s + 1e-9; t += tag_dt) {
      double step = s.walker_speed_m_s * tag_dt;
      while (step > 0) {
        const double d = std::hypot(to.x - at.x, to.y - at.y);
        if (d <= step) {
          at = to;
          step -= d;
          to = {s.area_x_m * u01(rng), s.area_y_m * u01(rng)};
        } else {
          at.x += (to.x - at.x) * step / d;
          at.y += (to.y - at.y) * step / d;
          step = 0;
        }
      }
      SimPose truth;
      truth.utime = Utime(s, t);
      truth.x_m = at.x;
      truth.y_m = at.y;
      truth.theta_rad = std::atan2(to.y - at.y, to.x - at.x);
      out.tag_truth.push_back(truth);
      out.tag_ids.push_back(w);
      range_epoch(truth.utime, w, at.x, at.y);
    }
  }
  std::stable_sort(out.ranges.begin(), out.ranges.end(),
                   [](const SimRanges& a, const SimRanges& b) { return a.utime < b.utime; });
  return out;
}

}  // namespace civnav::sim
