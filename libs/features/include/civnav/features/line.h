// Weighted total least squares lines with their covariance, and corners from two lines.
//
// A line is in normal form (alpha, rho): x cos(alpha) + z sin(alpha) = rho, rho >= 0, alpha in
// (-pi, pi]; its covariance is 2x2 in the order (alpha, rho).
//
// Fit: the maximum-likelihood line for points with covariances S_i (anisotropic): minimise
//   F = sum_i (n^T p_i - rho)^2 / (n^T S_i n),   n = (cos alpha, sin alpha),
// started by reweighted closed-form TLS (weights w_i = 1/(n^T S_i n) from the previous normal,
// first 1/trace S_i; with the weighted centroid's second moments Sxx, Sxz, Szz,
// alpha = atan2(-2 Sxz, Szz - Sxx)/2, the smallest eigenvector of the weighted scatter),
// then Gauss-Newton on the whitened residuals e_i = (n^T p_i - rho)/s_i(alpha), s_i^2 = n^T S_i n
// (the eigenvector alone ignores that the weights depend on alpha and is biased by anisotropic
// noise), until the whitened step is below 0.01 sigma (at most 10 steps). Covariance: (J^T J)^-1
// of those residuals, J_i = [t^T p_i/s_i - e_i ds_i/dalpha / s_i, -1/s_i],
// t = (-sin alpha, cos alpha) = dn/dalpha, ds_i/dalpha = t^T S_i n / s_i.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace civnav::features {

struct Line {
  double alpha_rad = 0;
  double rho_m = 0;
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();  ///< (alpha, rho)
  double chi2 = 0;  ///< sum of whitened squared residuals, F at the fit (dof = points - 2)
  Eigen::Vector2d Normal() const;     ///< (cos alpha, sin alpha)
  Eigen::Vector2d Direction() const;  ///< (-sin alpha, cos alpha)
  /// Signed distance n^T p - rho.
  double Distance(const Eigen::Vector2d& p) const;
  /// The foot of the perpendicular from p.
  Eigen::Vector2d Project(const Eigen::Vector2d& p) const;
};

/// Fits points (>= 2) with covariances (same count). `iterations`: reweighted closed-form passes
/// after the first (weights 1/trace S_i), before Gauss-Newton.
Line FitLine(const std::vector<Eigen::Vector2d>& points,
             const std::vector<Eigen::Matrix2d>& covariances, int iterations = 0);
/// The same on n consecutive points and covariances (no copies).
Line FitLine(const Eigen::Vector2d* points, const Eigen::Matrix2d* covariances, size_t n,
             int iterations = 0);

/// The maximum-likelihood fit (Gauss-Newton, as FitLine) started from `start` (alpha, rho) instead
/// of the closed form: for a caller that has a good start already (the extractor's trial fits
/// from running moments).
Line FitLineFrom(const Line& start, const Eigen::Vector2d* points,
                 const Eigen::Matrix2d* covariances, size_t n);
/// The same on points and symmetric covariances in structure-of-arrays form (x_i, z_i and the
/// covariance's entries xx, xz, zz): the extractor's, without copies. Stops after the first step
/// whose whitened length is below `stop_sigma` standard deviations (0.01 as FitLine; at most 10
/// steps); the covariance and chi2 are those at the point before that step.
Line FitLineFrom(const Line& start, const double* x, const double* z, const double* c_xx,
                 const double* c_xz, const double* c_zz, size_t n, double stop_sigma = 0.01);

/// Puts (alpha, rho) into normal form (rho >= 0, alpha in (-pi, pi]).
void Normalise(double* alpha_rad, double* rho_m);
/// An angle wrapped to (-pi, pi].
double WrapAngle(double a);

/// The chi-square statistic (2 dof) of "same line" for two independent fits: d^T (C1 + C2)^-1 d,
/// d = (wrapped alpha difference, rho difference).
double SameLineChi2(const Line& a, const Line& b);

/// The intersection of two lines and its Jacobian with respect to (alpha1, rho1, alpha2, rho2).
/// False when the lines are parallel (|sin(alpha2 - alpha1)| < 1e-9).
bool Intersect(const Line& l1, const Line& l2, Eigen::Vector2d* point,
               Eigen::Matrix<double, 2, 4>* jacobian = nullptr);
/// The same with the lines' normals given (n_i = l_i.Normal(), computed once by the caller).
bool Intersect(const Line& l1, const Line& l2, const Eigen::Vector2d& n1, const Eigen::Vector2d& n2,
               Eigen::Vector2d* point, Eigen::Matrix<double, 2, 4>* jacobian = nullptr);

}  // namespace civnav::features
