// Constructed range profiles for the feature tests: a rectangular room with a box in it, seen
// from the origin of the profile frame by a lidar or a structured-light model, with seeded noise
// from the noise model and the true corners (docs/corners.md).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "civnav/features/extractor.h"
#include "civnav/features/noise.h"
#include "civnav/sim/rooms_sim.h"

namespace civnav::features::testing {

using Wall = sim::Segment2;  // the rooms simulator's wall (civnav/sim/rooms_sim.h)

// Room x in [-w, w], z up to d (side walls from z = -d), and a square pillar turned 45 deg
// (a diamond) with its front corner at (0, z0) and its side corners at (+-h, z0 + h): the front
// faces meet the rays at about 45 deg, so the adaptive breakpoint rule does not cut them.
struct Room {
  double w = 2.0, d = 2.0, z0 = 0.8, h = 0.3;
  Room Scaled(double s) const { return {w * s, d * s, z0 * s, h * s}; }
  std::vector<Wall> Walls() const {
    using V = Eigen::Vector2d;
    return {{V(w, -d), V(w, d)},
            {V(w, d), V(-w, d)},
            {V(-w, d), V(-w, -d)},
            {V(0, z0), V(h, z0 + h)},
            {V(h, z0 + h), V(0, z0 + 2 * h)},
            {V(0, z0 + 2 * h), V(-h, z0 + h)},
            {V(-h, z0 + h), V(0, z0)}};
  }
};

struct TrueCorner {
  Eigen::Vector2d p;
  double theta1 = 0, theta2 = 0;
  bool wild1 = false, wild2 = false;
};

// The true corners in column order; `x_decreasing`: columns run from +x to -x (the lidar beam
// convention with angles increasing), else from -x to +x (structured light: u grows with x_p).
// Concave room corners, the pillar's convex front corner, and its two occluding side corners.
inline std::vector<TrueCorner> TrueCorners(const Room& r, bool x_decreasing) {
  using V = Eigen::Vector2d;
  std::vector<TrueCorner> c{{V(r.w, r.d), -M_PI / 2, M_PI, false, false},
                            {V(r.h, r.z0 + r.h), 0, -3 * M_PI / 4, true, false},
                            {V(0, r.z0), M_PI / 4, 3 * M_PI / 4, false, false},
                            {V(-r.h, r.z0 + r.h), -M_PI / 4, 0, false, true},
                            {V(-r.w, r.d), 0, -M_PI / 2, false, false}};
  if (x_decreasing) return c;
  std::vector<TrueCorner> m(c.rbegin(), c.rend());
  for (TrueCorner& t : m) {
    std::swap(t.theta1, t.theta2);
    std::swap(t.wild1, t.wild2);
  }
  return m;
}

// The first wall hit by the ray from `from` along unit u; infinity if none.
inline double Cast(const std::vector<Wall>& walls, const Eigen::Vector2d& u,
                   const Eigen::Vector2d& from = Eigen::Vector2d::Zero()) {
  return sim::CastRay(walls, u, from);
}

// A lidar scan: `beams` beams from -fov/2 to +fov/2 (angle a counter-clockwise from forward),
// range noise of the model (Gaussian, then quantised); beyond max_range: invalid.
inline std::vector<ProfilePoint> LidarScan(const Room& room, const NoiseModel& m, uint32_t seed,
                                           int beams = 361, double fov = M_PI,
                                           double max_range = 50) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  const auto walls = room.Walls();
  std::vector<ProfilePoint> out;
  for (int k = 0; k < beams; ++k) {
    const double a = -fov / 2 + fov * k / (beams - 1);
    const double r = Cast(walls, Eigen::Vector2d(-std::sin(a), std::cos(a)));
    double noisy = r + (m.a_m + m.b * r) * g(rng);
    if (m.quantisation_m > 0) noisy = m.quantisation_m * std::round(noisy / m.quantisation_m);
    ProfilePoint p = LidarPoint(noisy, a, k);
    p.valid = std::isfinite(r) && r <= max_range;
    if (!p.valid) p.x_m = p.z_m = 0;
    out.push_back(p);
  }
  return out;
}

// A structured-light profile: column u in [0, columns) looks along x/z = (u - cx)/f from the
// camera centre `camera` (in the profile frame); r(k) = z^2/(f baseline) (the triangulation's
// metres per pixel, z from the camera); noise sigma_px r(k) along the ray.
inline std::vector<ProfilePoint> StripeProfile(const Room& room, double sigma_px, uint32_t seed,
                                               int columns = 640, double f = 600,
                                               double baseline = 0.1,
                                               const Eigen::Vector2d& camera = {0, 0}) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  const auto walls = room.Walls();
  const double cx = 0.5 * (columns - 1);
  std::vector<ProfilePoint> out;
  for (int u = 0; u < columns; ++u) {
    const Eigen::Vector2d ray = Eigen::Vector2d((u - cx) / f, 1.0).normalized();
    const double t = Cast(walls, ray, camera);
    const Eigen::Vector2d p = t * ray;  // from the camera
    ProfilePoint q;
    q.column = u;
    q.resolution_m = p.y() * p.y() / (f * baseline);
    const Eigen::Vector2d noisy = camera + p + sigma_px * q.resolution_m * g(rng) * ray;
    q.x_m = noisy.x();
    q.z_m = noisy.y();
    out.push_back(q);
  }
  return out;
}

}  // namespace civnav::features::testing
