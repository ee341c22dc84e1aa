#include "civnav/core/chi2.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <mrpt/math/distributions.h>

namespace civnav {
namespace {

// Regularised lower incomplete gamma P(a, x), a > 0, x >= 0: the series for x < a + 1, the
// continued fraction (modified Lentz) for the upper part otherwise (Numerical Recipes, 6.2).
double RegularisedGammaP(double a, double x) {
  if (x <= 0.0) return 0.0;
  const double log_prefix = a * std::log(x) - x - std::lgamma(a);
  constexpr double kEps = 1e-16;
  constexpr int kMaxTerms = 10000;
  if (x < a + 1.0) {
    double term = 1.0 / a;
    double sum = term;
    for (int n = 1; n < kMaxTerms; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < std::abs(sum) * kEps) break;
    }
    return sum * std::exp(log_prefix);
  }
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a;
  double c = 1.0 / kTiny;
  double d = 1.0 / b;
  double h = d;
  for (int i = 1; i < kMaxTerms; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < kEps) break;
  }
  return 1.0 - std::exp(log_prefix) * h;
}

}  // namespace

double ChiSquareCdf(double x, int dof) {
  if (dof < 1) throw std::invalid_argument("ChiSquareCdf: dof = " + std::to_string(dof) + " < 1");
  if (std::isnan(x)) return std::numeric_limits<double>::quiet_NaN();
  if (x <= 0.0) return 0.0;
  if (std::isinf(x)) return 1.0;
  return RegularisedGammaP(0.5 * dof, 0.5 * x);
}

double ChiSquareQuantile(double p, int dof) {
  if (dof < 1)
    throw std::invalid_argument("ChiSquareQuantile: dof = " + std::to_string(dof) + " < 1");
  if (!(p > 0.0 && p < 1.0))
    throw std::invalid_argument("ChiSquareQuantile: probability " + std::to_string(p) +
                                " is not in (0, 1)");
  const double k = 0.5 * dof;
  double x = mrpt::math::chi2inv(p, static_cast<unsigned int>(dof));
  if (!(x > 0.0) || !std::isfinite(x)) x = dof;  // the approximation fails for tiny p
  // Newton on F(x) - p with the density f(x) = x^(k-1) e^(-x/2) / (2^k Gamma(k)), kept positive
  // by halving a step that would cross zero.
  for (int it = 0; it < 100; ++it) {
    const double f =
        std::exp((k - 1.0) * std::log(x) - 0.5 * x - k * std::log(2.0) - std::lgamma(k));
    if (!(f > 0.0) || !std::isfinite(f)) break;
    double step = (ChiSquareCdf(x, dof) - p) / f;
    while (x - step <= 0.0) step *= 0.5;
    x -= step;
    if (std::abs(step) <= 1e-13 * x) break;
  }
  return x;
}

}  // namespace civnav
