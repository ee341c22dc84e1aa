// Helpers shared by the displacement tests: the paper's poses and seeded noise.
#pragma once

#include <cmath>

#include <random>

#include "civnav/displacement/displacement.h"

namespace civnav::displacement::testing {

// The paper's simulated truth and start.
inline Vector6 PaperTruth() {
  return (Vector6() << 0.1, 1.02, 100, 0.001, 0.002, 0.003).finished();
}
inline Vector6 PaperStart() { return (Vector6() << 0, 0, 100, 0, 0, 0).finished(); }

// The paper's spot noise: uniform on [-kA, kA], so sigma^2 = a^2 / 3.
constexpr double kA = 0.001;
inline const double kSigma = kA / std::sqrt(3.0);

// Adds uniform noise in [-a, a] to every spot coordinate (and the range).
inline void AddUniformNoise(double a, std::mt19937* rng, Observation* obs) {
  std::uniform_real_distribution<double> u(-a, a);
  for (Spot& s : obs->spots) {
    s.uv_m.x() += u(*rng);
    s.uv_m.y() += u(*rng);
  }
  if (obs->range_m) *obs->range_m += u(*rng);
}

}  // namespace civnav::displacement::testing
