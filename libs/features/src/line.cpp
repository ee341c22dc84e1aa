#include "civnav/features/line.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace civnav::features {

Eigen::Vector2d Line::Normal() const { return {std::cos(alpha_rad), std::sin(alpha_rad)}; }
Eigen::Vector2d Line::Direction() const { return {-std::sin(alpha_rad), std::cos(alpha_rad)}; }
double Line::Distance(const Eigen::Vector2d& p) const { return Normal().dot(p) - rho_m; }
Eigen::Vector2d Line::Project(const Eigen::Vector2d& p) const {
  const Eigen::Vector2d nn = Normal();  // once (Distance's own)
  return p - (nn.dot(p) - rho_m) * nn;
}

double WrapAngle(double a) {
  if (a > -M_PI && a <= M_PI) return a;  // what remainder gives there (exact), without the call
  a = std::remainder(a, 2 * M_PI);       // [-pi, pi]
  return a <= -M_PI ? a + 2 * M_PI : a;
}

void Normalise(double* alpha_rad, double* rho_m) {
  if (*rho_m < 0) {
    *rho_m = -*rho_m;
    *alpha_rad += M_PI;
  }
  *alpha_rad = WrapAngle(*alpha_rad);
}

Line FitLine(const std::vector<Eigen::Vector2d>& points,
             const std::vector<Eigen::Matrix2d>& covariances, int iterations) {
  if (covariances.size() != points.size())
    throw std::invalid_argument("FitLine: needs one covariance per point");
  return FitLine(points.data(), covariances.data(), points.size(), iterations);
}

Line FitLine(const Eigen::Vector2d* points, const Eigen::Matrix2d* covariances, size_t n,
             int iterations) {
  if (n < 2) throw std::invalid_argument("FitLine: needs >= 2 points");
  // Closed-form weighted TLS from moments about the first point (for conditioning):
  // alpha = atan2(-2 Sxz, Szz - Sxx) / 2 minimises sum w (n^T (p - c))^2.
  const Eigen::Vector2d o = points[0];
  Line line;
  Eigen::Vector2d nn(1, 0);
  for (int it = 0; it <= iterations; ++it) {
    double sw = 0, sx = 0, sz = 0, sxx = 0, sxz = 0, szz = 0;
    for (size_t i = 0; i < n; ++i) {
      const double w = it == 0 ? 1.0 / covariances[i].trace() : 1.0 / nn.dot(covariances[i] * nn);
      const double x = points[i].x() - o.x(), z = points[i].y() - o.y();
      sw += w;
      sx += w * x;
      sz += w * z;
      sxx += w * x * x;
      sxz += w * x * z;
      szz += w * z * z;
    }
    const double cx = sx / sw, cz = sz / sw;
    const double mxx = sxx - sw * cx * cx, mxz = sxz - sw * cx * cz, mzz = szz - sw * cz * cz;
    line.alpha_rad = 0.5 * std::atan2(-2 * mxz, mzz - mxx);
    nn = line.Normal();
    line.rho_m = nn.dot(Eigen::Vector2d(cx, cz) + o);
    Normalise(&line.alpha_rad, &line.rho_m);
    nn = line.Normal();
  }
  return FitLineFrom(line, points, covariances, n);
}

Line FitLineFrom(const Line& start, const Eigen::Vector2d* points,
                 const Eigen::Matrix2d* covariances, size_t n) {
  if (n < 2) throw std::invalid_argument("FitLineFrom: needs >= 2 points");
  // The structure-of-arrays form's input (kept between calls; one set per thread).
  static thread_local std::vector<double> x, z, cxx, cxz, czz;
  x.resize(n);
  z.resize(n);
  cxx.resize(n);
  cxz.resize(n);
  czz.resize(n);
  for (size_t i = 0; i < n; ++i) {
    x[i] = points[i].x();
    z[i] = points[i].y();
    cxx[i] = covariances[i](0, 0);
    cxz[i] = covariances[i](0, 1);
    czz[i] = covariances[i](1, 1);
  }
  return FitLineFrom(start, x.data(), z.data(), cxx.data(), cxz.data(), czz.data(), n);
}

Line FitLineFrom(const Line& start, const double* px, const double* pz, const double* cxx,
                 const double* cxz, const double* czz, size_t n, double stop_sigma) {
  if (n < 2) throw std::invalid_argument("FitLineFrom: needs >= 2 points");
  Line line = start;
  // Gauss-Newton on the whitened residuals e_i = (n^T p_i - rho) / s_i(alpha), s_i^2 = n^T S_i n:
  // the weights depend on alpha, which the reweighted closed form ignores (and which biases it
  // by the anisotropy of the noise).
  //
  // Per step, in blocks of kBlock points: first the per-point terms (independent of each other,
  // so the loops vectorise: packed divisions and square roots), then the sums in point order
  // (the same operations in the same order as one loop doing both).
  constexpr size_t kBlock = 64;
  double jr[kBlock], ja[kBlock], ee[kBlock], sn0[kBlock], sn1[kBlock], inv_s2[kBlock],
      inv_s[kBlock];
  Eigen::Matrix2d info = Eigen::Matrix2d::Zero();
  const double stop2 = stop_sigma * stop_sigma;
  for (int step = 0; step < 10; ++step) {
    const double ca = std::cos(line.alpha_rad), sa = std::sin(line.alpha_rad);
    const double n0 = ca, n1 = sa, t0 = -sa, t1 = ca, rho = line.rho_m;
    double i00 = 0, i01 = 0, i11 = 0, g0 = 0, g1 = 0, chi2 = 0;
    for (size_t b = 0; b < n; b += kBlock) {
      const size_t m = std::min(kBlock, n - b);
      const double *x = px + b, *z = pz + b, *c00 = cxx + b, *c01 = cxz + b, *c11 = czz + b;
      for (size_t i = 0; i < m; ++i) {  // sn = S n, s^2 = n^T S n
        sn0[i] = c00[i] * n0 + c01[i] * n1;
        sn1[i] = c01[i] * n0 + c11[i] * n1;
        inv_s2[i] = 1.0 / (n0 * sn0[i] + n1 * sn1[i]);
        inv_s[i] = std::sqrt(inv_s2[i]);
      }
      for (size_t i = 0; i < m; ++i) {  // de/dalpha = (t^T p) / s - r (t^T S n) / s^3
        const double r = (n0 * x[i] + n1 * z[i]) - rho;
        ee[i] = r * inv_s[i];
        ja[i] = ((t0 * x[i] + t1 * z[i]) - r * (t0 * sn0[i] + t1 * sn1[i]) * inv_s2[i]) * inv_s[i];
        jr[i] = -inv_s[i];
      }
      for (size_t i = 0; i < m; ++i) {
        i00 += ja[i] * ja[i];
        i01 += ja[i] * jr[i];
        i11 += jr[i] * jr[i];
        g0 += ja[i] * ee[i];
        g1 += jr[i] * ee[i];
        chi2 += ee[i] * ee[i];
      }
    }
    info << i00, i01, i01, i11;
    const Eigen::Vector2d g(g0, g1);
    line.chi2 = chi2;
    const Eigen::Vector2d delta = -info.ldlt().solve(g);
    if (!delta.allFinite()) break;
    line.alpha_rad += delta(0);
    line.rho_m += delta(1);
    Normalise(&line.alpha_rad, &line.rho_m);
    // Converged when the step is small against the line's own uncertainty (whitened length
    // below stop_sigma standard deviations); the covariance is that of the point before the step.
    if (delta.dot(info * delta) < stop2) break;
  }
  line.covariance = info.inverse();
  return line;
}

double SameLineChi2(const Line& a, const Line& b) {
  const Eigen::Vector2d d(WrapAngle(a.alpha_rad - b.alpha_rad), a.rho_m - b.rho_m);
  const Eigen::Matrix2d s = a.covariance + b.covariance;
  return d.dot(s.inverse() * d);
}

bool Intersect(const Line& l1, const Line& l2, Eigen::Vector2d* point,
               Eigen::Matrix<double, 2, 4>* jacobian) {
  return Intersect(l1, l2, l1.Normal(), l2.Normal(), point, jacobian);
}

bool Intersect(const Line& l1, const Line& l2, const Eigen::Vector2d& n1, const Eigen::Vector2d& n2,
               Eigen::Vector2d* point, Eigen::Matrix<double, 2, 4>* jacobian) {
  Eigen::Matrix2d a;
  a.row(0) = n1.transpose();
  a.row(1) = n2.transpose();
  const double det = a.determinant();  // sin(alpha2 - alpha1)
  if (std::abs(det) < 1e-9) return false;
  const Eigen::Matrix2d ai = a.inverse();
  const Eigen::Vector2d p = ai * Eigen::Vector2d(l1.rho_m, l2.rho_m);
  *point = p;
  if (jacobian) {
    // A p = b: dp = A^-1 (db - dA p); d(row i)/d alpha_i = t_i^T.
    // t_i = (-n_i.z, n_i.x): Direction() exactly.
    jacobian->col(0) = -ai.col(0) * Eigen::Vector2d(-n1.y(), n1.x()).dot(p);
    jacobian->col(1) = ai.col(0);
    jacobian->col(2) = -ai.col(1) * Eigen::Vector2d(-n2.y(), n2.x()).dot(p);
    jacobian->col(3) = ai.col(1);
  }
  return true;
}

}  // namespace civnav::features
