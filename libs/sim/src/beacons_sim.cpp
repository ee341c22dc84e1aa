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

double Wrap(double a) { return std::remainder(a, 2 * M_PI); }

// The robot's motion over time: straight legs at constant speed, corners on an arc at the turn
// rate (radius speed / turn rate), or turned on the spot at that rate where the arc does not fit
// between the neighbouring corners, and a turn on the spot at each end of the path before it is
// driven back. Repeats forth and back.
class Trajectory {
 public:
  Trajectory(const std::vector<Point>& p, double speed, double turn_rate)
      : v_(speed), w_(turn_rate) {
    std::vector<Point> back(p.rbegin(), p.rend());
    Add(p);
    Add(back);
    period_ = t_.back();
  }

  SimPose At(double t) const {
    if (period_ > 0) t = std::fmod(t, period_);
    size_t i = static_cast<size_t>(std::upper_bound(t_.begin(), t_.end(), t) - t_.begin());
    i = std::min(std::max<size_t>(i, 1), prims_.size()) - 1;
    const Prim& m = prims_[i];
    const double u = std::min(t - t_[i], m.duration);
    SimPose out;
    if (m.kind == Prim::kLine) {
      out.x_m = m.x + v_ * u * std::cos(m.heading);
      out.y_m = m.y + v_ * u * std::sin(m.heading);
      out.theta_rad = m.heading;
    } else {
      const double sign = m.turn >= 0 ? 1.0 : -1.0;
      const double h = m.heading + sign * w_ * u;
      out.theta_rad = Wrap(h);
      if (m.kind == Prim::kSpot) {
        out.x_m = m.x;
        out.y_m = m.y;
      } else {  // arc of radius r = v / w about the centre left (or right) of the start
        const double r = v_ / w_;
        const double cx = m.x - sign * r * std::sin(m.heading);
        const double cy = m.y + sign * r * std::cos(m.heading);
        out.x_m = cx + sign * r * std::sin(h);
        out.y_m = cy - sign * r * std::cos(h);
      }
    }
    return out;
  }

 private:
  struct Prim {
    enum Kind { kLine, kArc, kSpot } kind;
    double x, y, heading;  // at the start
    double turn;           // signed heading change (arc, spot)
    double duration;
  };

  void Push(Prim m) {
    if (m.duration <= 0) return;
    if (t_.empty()) t_.push_back(0);
    prims_.push_back(m);
    t_.push_back(t_.back() + m.duration);
  }

  void Turn(Prim::Kind kind, double x, double y, double heading, double turn) {
    const double duration = std::fabs(turn) / w_;
    Push({kind, x, y, heading, turn, duration});
  }

  // One pass along p, ending with a half turn on the spot at its last point.
  void Add(const std::vector<Point>& p) {
    const size_t n = p.size();
    std::vector<double> len(n, 0), head(n, 0), cut(n, 0);  // per segment i -> i+1
    for (size_t i = 0; i + 1 < n; ++i) {
      len[i] = std::hypot(p[i + 1].x - p[i].x, p[i + 1].y - p[i].y);
      head[i] = std::atan2(p[i + 1].y - p[i].y, p[i + 1].x - p[i].x);
    }
    // A corner at vertex i (0 < i < n-1) is an arc when its tangent length fits into half of
    // each neighbouring segment; cut[i] is that tangent length (0: turned on the spot).
    const double r = v_ / w_;
    for (size_t i = 1; i + 1 < n; ++i) {
      const double a = std::fabs(Wrap(head[i] - head[i - 1]));
      const double d = r * std::tan(0.5 * a);
      if (a > 1e-12 && a < M_PI - 1e-6 && d <= 0.5 * std::min(len[i - 1], len[i])) cut[i] = d;
    }
    for (size_t i = 0; i + 1 < n; ++i) {
      const double from = cut[i], to = cut[i + 1];
      const double x = p[i].x + from * std::cos(head[i]), y = p[i].y + from * std::sin(head[i]);
      Push({Prim::kLine, x, y, head[i], 0, (len[i] - from - to) / v_});
      if (i + 2 < n) {
        const double turn = Wrap(head[i + 1] - head[i]);
        const double ex = p[i + 1].x - to * std::cos(head[i]);
        const double ey = p[i + 1].y - to * std::sin(head[i]);
        Turn(to > 0 ? Prim::kArc : Prim::kSpot, ex, ey, head[i], turn);
      }
    }
    Turn(Prim::kSpot, p[n - 1].x, p[n - 1].y, head[n - 2], M_PI);
  }

  double v_, w_;
  std::vector<Prim> prims_;
  std::vector<double> t_;  // start time of each primitive, and the end
  double period_ = 0;
};

std::vector<Point> LawnMower(const BeaconScenario& s) {
  std::vector<Point> p;
  const double x0 = s.margin_m, x1 = s.area_x_m - s.margin_m;
  bool right = true;
  for (double y = s.margin_m; y <= s.area_y_m - s.margin_m + 1e-9; y += s.lane_spacing_m) {
    p.push_back({right ? x0 : x1, y});
    p.push_back({right ? x1 : x0, y});
    right = !right;
  }
  return p;
}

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
  if (!(turn_rate_rad_s > 0) || !std::isfinite(turn_rate_rad_s)) {
    return fail("turn_rate_rad_s must be > 0 (finite)");
  }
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
  const Trajectory path(LawnMower(s), s.speed_m_s, s.turn_rate_rad_s);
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
    SimPose p = path.At(t);
    p.utime = Utime(s, t);
    const double c = std::cos(prev.theta_rad), sn = std::sin(prev.theta_rad);
    const double dx = p.x_m - prev.x_m, dy = p.y_m - prev.y_m;
    const OdometryIncrement exact{c * dx + sn * dy, -sn * dx + c * dy,
                                  Wrap(p.theta_rad - prev.theta_rad)};
    out.odometry.push_back({p.utime, degrader.Degrade(exact, odo_dt), p});
    prev = p;
    while (next_range <= t + 1e-9) {
      const SimPose r = path.At(next_range);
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
