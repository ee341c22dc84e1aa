// The chi-square distribution, once for every civnav estimator and evaluation: its CDF and its
// quantile. Gates and consistency bands are expressed as probabilities (`gate_probability =
// 0.999`) and turned into thresholds here.
//
// The quantile starts from MRPT's mrpt::math::chi2inv (the Wilson-Hilferty approximation, about
// 2% off for 2 dof at 0.999) and is refined by Newton's method on the exact CDF, the regularised
// lower incomplete gamma function P(dof/2, x/2), until it is exact to ~1e-12 relative.
#pragma once

namespace civnav {

/// P(X <= x) for X ~ chi-square(dof). dof >= 1; x <= 0 gives 0.
double ChiSquareCdf(double x, int dof);

/// The x with ChiSquareCdf(x, dof) = p, for 0 < p < 1 and dof >= 1.
/// Throws std::invalid_argument outside that domain.
double ChiSquareQuantile(double p, int dof);

}  // namespace civnav
