// Seeded degradation of recorded planar odometry: real odometry drifts tens of metres over a run
// like CMU Plaza 1, whose own odometry is unusually clean, so filters are also tested on the same
// log with its odometry made worse in a stated, repeatable way.
//
// Model, per odometry step k (increment (dx, dy, dtheta) in the robot frame at the step's start,
// length d = |(dx, dy)|, duration dt_s since the previous step, 0 for the first):
//   bias_k      = bias_{k-1} + heading_bias_walk_rad_per_s_sqrt_s * sqrt(dt_s) * n1
//                 (bias_0 = +-heading_bias_rad_per_s, the sign drawn from the seed)
//   e_k         = bias_k * dt_s + heading_noise_rad_per_sqrt_m * sqrt(d) * n2
//   dtheta'     = dtheta + e_k
//   (dx', dy')  = (1 + scale_noise * n3) * R(e_k / 2) * (dx, dy)
// with n1, n2, n3 independent standard normal draws of a std::mt19937_64 seeded with `seed`. The
// translation turns by half the heading error, so an increment integrated at its mid-step heading
// stays integrated at its (wrong) mid-step heading. Same seed, same input: same output.
#pragma once

#include <cstdint>
#include <random>
#include <string>

namespace civnav::sim {

struct OdometryDegradeOptions {
  uint64_t seed = 1;
  /// Constant part of the heading-rate bias. The default drifts the Plaza 1 odometry by about
  /// 30 m (docs/beacons.md).
  double heading_bias_rad_per_s = 5e-4;
  /// Random walk of that bias.
  double heading_bias_walk_rad_per_s_sqrt_s = 2e-6;
  /// White heading noise, growing with the square root of the distance travelled.
  double heading_noise_rad_per_sqrt_m = 0.002;
  /// Relative noise of each step's length.
  double scale_noise = 0.02;

  /// True when every value is finite and non-negative; otherwise `error` names the option.
  bool IsValid(std::string* error) const;
};

/// A planar increment in the robot frame at the start of the step.
struct OdometryIncrement {
  double dx_m = 0;
  double dy_m = 0;
  double dtheta_rad = 0;
};

class OdometryDegrader {
 public:
  /// Throws std::invalid_argument when the options are not valid.
  explicit OdometryDegrader(const OdometryDegradeOptions& options);

  /// The degraded increment of the next step, `dt_s` (>= 0) after the previous one.
  OdometryIncrement Degrade(const OdometryIncrement& step, double dt_s);

  /// The current heading-rate bias (rad/s).
  double bias_rad_per_s() const { return bias_; }

 private:
  OdometryDegradeOptions options_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  double bias_ = 0;
};

}  // namespace civnav::sim
