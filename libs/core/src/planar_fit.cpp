#include "civnav/core/planar_fit.h"

#include <cmath>

namespace civnav::core {

void PlanarTransform::Apply(double x, double y, double* ox, double* oy) const {
  const double c = std::cos(theta), s = std::sin(theta);
  *ox = scale * (c * x - s * y) + tx;
  *oy = scale * (s * x + c * y) + ty;
}

void PlanarTransform::Transform(double* sxx, double* sxy, double* syy) const {
  const double c = std::cos(theta), s = std::sin(theta), k = scale * scale;
  const double a = *sxx, b = *sxy, d = *syy;
  *sxx = k * (c * c * a - 2.0 * c * s * b + s * s * d);
  *sxy = k * (c * s * (a - d) + (c * c - s * s) * b);
  *syy = k * (s * s * a + 2.0 * c * s * b + c * c * d);
}

void PlanarFit::Add(double px, double py, double qx, double qy) {
  pairs_.push_back({px, py, qx, qy});
}

PlanarFit::Moments PlanarFit::Compute() const {
  Moments m;
  if (pairs_.empty()) return m;
  for (const Pair& p : pairs_) {
    m.pcx += p.px;
    m.pcy += p.py;
    m.qcx += p.qx;
    m.qcy += p.qy;
  }
  const double n = static_cast<double>(pairs_.size());
  m.pcx /= n;
  m.pcy /= n;
  m.qcx /= n;
  m.qcy /= n;
  for (const Pair& p : pairs_) {
    const double ax = p.px - m.pcx, ay = p.py - m.pcy;
    const double bx = p.qx - m.qcx, by = p.qy - m.qcy;
    m.c += ax * bx + ay * by;
    m.s += ax * by - ay * bx;
    m.pp += ax * ax + ay * ay;
  }
  return m;
}

PlanarTransform PlanarFit::From(const Moments& m, double scale) {
  PlanarTransform t;
  t.theta = (m.c == 0 && m.s == 0) ? 0.0 : std::atan2(m.s, m.c);
  t.scale = scale;
  const double c = std::cos(t.theta), s = std::sin(t.theta);
  t.tx = m.qcx - scale * (c * m.pcx - s * m.pcy);
  t.ty = m.qcy - scale * (s * m.pcx + c * m.pcy);
  return t;
}

double PlanarFit::Spread() const { return pairs_.size() < 2 ? 0.0 : Compute().pp; }

PlanarTransform PlanarFit::Rigid() const { return From(Compute(), 1.0); }

PlanarTransform PlanarFit::Similarity() const {
  const Moments m = Compute();
  // Umeyama: scale = trace(D S) / sigma_p^2; in 2D the singular values' sum is |(C, S)|.
  const double scale = m.pp > 0 ? std::hypot(m.c, m.s) / m.pp : 1.0;
  return From(m, scale > 0 ? scale : 1.0);
}

double PlanarFit::Rms(const PlanarTransform& t) const {
  if (pairs_.empty()) return 0.0;
  double e = 0;
  for (const Pair& p : pairs_) {
    double x, y;
    t.Apply(p.px, p.py, &x, &y);
    e += (x - p.qx) * (x - p.qx) + (y - p.qy) * (y - p.qy);
  }
  return std::sqrt(e / static_cast<double>(pairs_.size()));
}

}  // namespace civnav::core
