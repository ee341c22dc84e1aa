#include "civnav/beacons/align.h"

#include <cmath>

namespace civnav::beacons {

void Rigid2::Apply(double x, double y, double* ox, double* oy) const {
  const double c = std::cos(theta), s = std::sin(theta);
  *ox = c * x - s * y + tx;
  *oy = s * x + c * y + ty;
}

void Rigid2::Rotate(double* sxx, double* sxy, double* syy) const {
  const double c = std::cos(theta), s = std::sin(theta);
  // R S R^T
  const double a = *sxx, b = *sxy, d = *syy;
  *sxx = c * c * a - 2.0 * c * s * b + s * s * d;
  *sxy = c * s * (a - d) + (c * c - s * s) * b;
  *syy = s * s * a + 2.0 * c * s * b + c * c * d;
}

bool FitRigid2(const std::vector<std::pair<double, double>>& from,
               const std::vector<std::pair<double, double>>& to, Rigid2* out, double* rms) {
  const size_t n = from.size();
  if (n < 2 || to.size() != n) return false;
  double px = 0, py = 0, qx = 0, qy = 0;
  for (size_t i = 0; i < n; ++i) {
    px += from[i].first, py += from[i].second, qx += to[i].first, qy += to[i].second;
  }
  px /= n, py /= n, qx /= n, qy /= n;
  double s = 0, c = 0, spread = 0;
  for (size_t i = 0; i < n; ++i) {
    const double ax = from[i].first - px, ay = from[i].second - py;
    const double bx = to[i].first - qx, by = to[i].second - qy;
    s += ax * by - ay * bx;
    c += ax * bx + ay * by;
    spread += ax * ax + ay * ay;
  }
  if (!(spread > 1e-12) || !std::isfinite(s) || !std::isfinite(c)) return false;
  Rigid2 r;
  r.theta = std::atan2(s, c);
  const double cs = std::cos(r.theta), sn = std::sin(r.theta);
  r.tx = qx - (cs * px - sn * py);
  r.ty = qy - (sn * px + cs * py);
  if (rms != nullptr) {
    double e = 0;
    for (size_t i = 0; i < n; ++i) {
      double x, y;
      r.Apply(from[i].first, from[i].second, &x, &y);
      e += (x - to[i].first) * (x - to[i].first) + (y - to[i].second) * (y - to[i].second);
    }
    *rms = std::sqrt(e / n);
  }
  *out = r;
  return true;
}

}  // namespace civnav::beacons
