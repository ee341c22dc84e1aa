#include "civnav/features/line.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <stdexcept>

namespace civnav::features {

Eigen::Vector2d Line::Normal() const { return {std::cos(alpha_rad), std::sin(alpha_rad)}; }
Eigen::Vector2d Line::Direction() const { return {-std::sin(alpha_rad), std::cos(alpha_rad)}; }
double Line::Distance(const Eigen::Vector2d& p) const { return Normal().dot(p) - rho_m; }
Eigen::Vector2d Line::Project(const Eigen::Vector2d& p) const { return p - Distance(p) * Normal(); }

double WrapAngle(double a) {
  a = std::remainder(a, 2 * M_PI);  // [-pi, pi]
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
  const size_t n = points.size();
  if (n < 2 || covariances.size() != n)
    throw std::invalid_argument("FitLine: needs >= 2 points and one covariance per point");
  std::vector<double> w(n);
  for (size_t i = 0; i < n; ++i) w[i] = 1.0 / covariances[i].trace();
  Line line;
  for (int it = 0; it <= iterations; ++it) {
    double sw = 0;
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (size_t i = 0; i < n; ++i) {
      sw += w[i];
      c += w[i] * points[i];
    }
    c /= sw;
    Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d d = points[i] - c;
      scatter += w[i] * d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(scatter);
    const Eigen::Vector2d normal = eig.eigenvectors().col(0);  // smallest eigenvalue
    line.alpha_rad = std::atan2(normal.y(), normal.x());
    line.rho_m = normal.dot(c);
    Normalise(&line.alpha_rad, &line.rho_m);
    const Eigen::Vector2d nn = line.Normal();
    for (size_t i = 0; i < n; ++i) w[i] = 1.0 / (nn.dot(covariances[i] * nn));
  }
  // Gauss-Newton on the whitened residuals e_i = (n^T p_i - rho) / s_i(alpha), s_i^2 = n^T S_i n:
  // the weights depend on alpha, which the reweighted eigenvector ignores (and which biases it by
  // the anisotropy of the noise).
  Eigen::Matrix2d info = Eigen::Matrix2d::Zero();
  for (int step = 0; step < 10; ++step) {
    const Eigen::Vector2d nn = line.Normal(), t = line.Direction();
    info.setZero();
    Eigen::Vector2d g = Eigen::Vector2d::Zero();
    line.chi2 = 0;
    for (size_t i = 0; i < n; ++i) {
      const double s2 = nn.dot(covariances[i] * nn), s = std::sqrt(s2);
      const double r = nn.dot(points[i]) - line.rho_m;
      const double e = r / s;
      const double ds = t.dot(covariances[i] * nn) / s;
      const Eigen::Vector2d j(t.dot(points[i]) / s - r * ds / s2, -1.0 / s);
      info += j * j.transpose();
      g += j * e;
      line.chi2 += e * e;
    }
    const Eigen::Vector2d delta = -info.ldlt().solve(g);
    if (!delta.allFinite()) break;
    line.alpha_rad += delta(0);
    line.rho_m += delta(1);
    Normalise(&line.alpha_rad, &line.rho_m);
    // Converged when the step is tiny against the line's own uncertainty (whitened length
    // below 1e-4 standard deviations); the covariance is that of the point before the step.
    if (delta.dot(info * delta) < 1e-8) break;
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
  Eigen::Matrix2d a;
  a.row(0) = l1.Normal().transpose();
  a.row(1) = l2.Normal().transpose();
  const double det = a.determinant();  // sin(alpha2 - alpha1)
  if (std::abs(det) < 1e-9) return false;
  const Eigen::Matrix2d ai = a.inverse();
  const Eigen::Vector2d p = ai * Eigen::Vector2d(l1.rho_m, l2.rho_m);
  *point = p;
  if (jacobian) {
    // A p = b: dp = A^-1 (db - dA p); d(row i)/d alpha_i = t_i^T.
    jacobian->col(0) = -ai.col(0) * l1.Direction().dot(p);
    jacobian->col(1) = ai.col(0);
    jacobian->col(2) = -ai.col(1) * l2.Direction().dot(p);
    jacobian->col(3) = ai.col(1);
  }
  return true;
}

}  // namespace civnav::features
