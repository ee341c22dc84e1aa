#include "civnav/beacons/align.h"

#include <cmath>

#include "civnav/core/planar_fit.h"

namespace civnav::beacons {

namespace {
core::PlanarTransform Planar(const Rigid2& r) { return {r.theta, 1.0, r.tx, r.ty}; }
}  // namespace

void Rigid2::Apply(double x, double y, double* ox, double* oy) const {
  Planar(*this).Apply(x, y, ox, oy);
}

void Rigid2::Rotate(double* sxx, double* sxy, double* syy) const {
  Planar(*this).Transform(sxx, sxy, syy);
}

bool FitRigid2(const std::vector<std::pair<double, double>>& from,
               const std::vector<std::pair<double, double>>& to, Rigid2* out, double* rms) {
  const size_t n = from.size();
  if (n < 2 || to.size() != n) return false;
  core::PlanarFit fit;
  for (size_t i = 0; i < n; ++i) fit.Add(from[i].first, from[i].second, to[i].first, to[i].second);
  if (!(fit.Spread() > 1e-12)) return false;
  const core::PlanarTransform t = fit.Rigid();
  if (!std::isfinite(t.theta) || !std::isfinite(t.tx) || !std::isfinite(t.ty)) return false;
  if (rms != nullptr) *rms = fit.Rms(t);
  *out = Rigid2{t.tx, t.ty, t.theta};
  return true;
}

}  // namespace civnav::beacons
