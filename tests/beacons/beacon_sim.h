// A small seeded simulator for the beacons tests: a robot drives laps of a rectangle among
// ID'd beacons; odometry with noise and a heading bias, ranges with noise, scale, bias and
// non-line-of-sight outliers. Ground truth stays here: the filter never sees it.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "civnav/beacons/slam.h"

namespace civnav::beacons::testing {

struct SimBeacon {
  int32_t id;
  double x, y;
};

struct SimOptions {
  double width_m = 20, height_m = 14;
  int laps = 3;
  double step_m = 0.2;
  double odo_sigma_xy_m = 0.005, odo_sigma_theta_rad = 0.002;
  double heading_bias_rad_per_m = 0.0;  ///< true heading = odometry heading - bias * distance
  double range_sigma_m = 0.05, range_scale = 1.0, range_bias_m = 0.0, dz_m = 0.0;
  double outlier_prob = 0.0;  ///< NLOS: + U(0, 5) m
  int range_every = 2;        ///< odometry steps per range (one beacon at a time, round robin)
  unsigned seed = 1;
};

struct SimEvent {
  int64_t utime;
  bool is_range;
  double dx, dy, dtheta;  // odometry
  RangeReading range;
};

struct SimRun {
  std::vector<SimEvent> events;
  std::vector<Pose2> truth;  // per odometry step, the start pose first
};

inline SimRun Simulate(const std::vector<SimBeacon>& beacons, const SimOptions& o) {
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  SimRun run;
  Pose2 p;
  run.truth.push_back(p);
  int64_t t = 1000000;
  int k = 0;
  size_t next_beacon = 0;
  const double sides[4] = {o.width_m, o.height_m, o.width_m, o.height_m};
  for (int lap = 0; lap < o.laps; ++lap) {
    for (int side = 0; side < 4; ++side) {
      const int steps = static_cast<int>(sides[side] / o.step_m);
      for (int i = 0; i < steps + 8; ++i) {
        // Straight steps, then 8 steps turning 90 degrees on the spot-ish.
        const bool turn = i >= steps;
        const double ds = turn ? 0.05 : o.step_m;
        const double dth = turn ? M_PI / 2 / 8 : 0.0;
        const Pose2 q{p.x + std::cos(p.theta) * ds, p.y + std::sin(p.theta) * ds, p.theta + dth};
        // Odometry reports the true increment, noisy, with the heading bias.
        SimEvent e{};
        t += 200000;
        e.utime = t;
        e.dx = ds + o.odo_sigma_xy_m * n(rng);
        e.dy = o.odo_sigma_xy_m * n(rng);
        e.dtheta = dth + o.odo_sigma_theta_rad * n(rng) - o.heading_bias_rad_per_m * ds;
        run.events.push_back(e);
        p = q;
        run.truth.push_back(p);
        if (++k % o.range_every == 0) {
          const SimBeacon& b = beacons[next_beacon++ % beacons.size()];
          const double d =
              std::sqrt((b.x - p.x) * (b.x - p.x) + (b.y - p.y) * (b.y - p.y) + o.dz_m * o.dz_m);
          double r = o.range_scale * d + o.range_bias_m + o.range_sigma_m * n(rng);
          if (u(rng) < o.outlier_prob) r += 5.0 * u(rng);
          SimEvent re{};
          re.utime = t + 1000;
          re.is_range = true;
          re.range = RangeReading{b.id, r};
          run.events.push_back(re);
        }
      }
    }
  }
  return run;
}

inline void Feed(BeaconSlam& slam, const SimRun& run) {
  for (const SimEvent& e : run.events) {
    if (e.is_range) {
      slam.Ranges(e.utime, {e.range});
    } else {
      slam.Odometry(e.utime, e.dx, e.dy, e.dtheta);
    }
  }
}

inline std::vector<SimBeacon> FourBeacons() {
  return {{101, -4.0, 5.0}, {7, 24.0, -3.0}, {55, 10.0, 18.0}, {3000, 12.0, 6.0}};
}

}  // namespace civnav::beacons::testing
