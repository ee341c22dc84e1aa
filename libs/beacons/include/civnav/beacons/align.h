// Rigid SE(2) alignment of a map (and its path) to a few surveyed points: the least-squares
// rotation and translation (no scale) taking the estimated positions onto the surveyed ones.
#pragma once

#include <utility>
#include <vector>

namespace civnav::beacons {

/// A rigid SE(2) transform p' = R(theta) p + (tx, ty).
struct Rigid2 {
  double tx = 0.0, ty = 0.0, theta = 0.0;
  void Apply(double x, double y, double* ox, double* oy) const;
  /// Rotates a covariance (sxx, sxy, syy) in place.
  void Rotate(double* sxx, double* sxy, double* syy) const;
};

/// The least-squares rigid transform taking `from[i]` onto `to[i]` (at least 2 pairs, not all
/// at one point). False when it is not determined. *rms the residual RMS after the fit.
bool FitRigid2(const std::vector<std::pair<double, double>>& from,
               const std::vector<std::pair<double, double>>& to, Rigid2* out, double* rms);

}  // namespace civnav::beacons
