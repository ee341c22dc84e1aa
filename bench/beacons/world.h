// A robot circling among N beacons with random 31-bit IDs, for the beacons benchmarks.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <unordered_set>
#include <vector>

#include "civnav/beacons/slam.h"

namespace civnav::beacons::bench {

struct World {
  struct B {
    int32_t id;
    double x, y;
  };
  std::vector<B> beacons;
  std::mt19937_64 rng;
  double x = 0, y = 0, theta = 0;

  World(size_t n, uint64_t seed) : rng(seed) {
    std::uniform_real_distribution<double> pos(-100.0, 100.0);
    std::uniform_int_distribution<int32_t> id(0, INT32_MAX);
    std::unordered_set<int32_t> used;
    while (beacons.size() < n) {
      const int32_t i = id(rng);
      if (used.insert(i).second) beacons.push_back({i, pos(rng), pos(rng)});
    }
  }
  /// One odometry step of a 40 m circle: feeds the filter, moves the true robot.
  void Step(BeaconSlam& slam) {
    const double ds = 0.2, dth = ds / 40.0;
    std::normal_distribution<double> n(0.0, 0.002);
    slam.Odometry(0, ds + n(rng), n(rng), dth + n(rng));
    x += std::cos(theta) * ds, y += std::sin(theta) * ds, theta += dth;
  }
  const B& Pick() { return beacons[rng() % beacons.size()]; }
  RangeReading Range(const B& b) {
    std::normal_distribution<double> n(0.0, 0.1);
    return {b.id, std::hypot(b.x - x, b.y - y) + n(rng)};
  }
};

inline BeaconSlamSettings Settings(int particles) {
  BeaconSlamSettings s;
  s.particles = particles;
  s.range.max_range_m = 400.0;
  s.range.sigma_m = 0.1;  // the ranges of World
  return s;
}

}  // namespace civnav::beacons::bench
