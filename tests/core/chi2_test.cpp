#include "civnav/core/chi2.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

namespace civnav {
namespace {

// Reference quantiles from published chi-square tables (R's qchisq), to the digits printed there.
TEST(ChiSquare, QuantileMatchesTables) {
  EXPECT_NEAR(ChiSquareQuantile(0.999, 2), 13.815510558, 1e-8);  // = -2 ln(0.001), exact
  EXPECT_NEAR(ChiSquareQuantile(0.95, 1), 3.841458821, 1e-8);
  EXPECT_NEAR(ChiSquareQuantile(0.99, 3), 11.344866730, 1e-8);
  EXPECT_NEAR(ChiSquareQuantile(0.999, 6), 22.457744484, 1e-8);
  EXPECT_NEAR(ChiSquareQuantile(0.025, 10), 3.246972780, 1e-8);
  EXPECT_NEAR(ChiSquareQuantile(0.975, 500), 563.8515, 1e-3);
  EXPECT_NEAR(ChiSquareQuantile(1e-6, 1), 1.570796e-12, 1e-16);  // p^2 pi / 2 for small p
}

TEST(ChiSquare, CdfIsTheInverse) {
  for (int dof : {1, 2, 3, 5, 8, 40, 1000})
    for (double p : {1e-4, 0.025, 0.5, 0.9, 0.999, 1 - 1e-9})
      EXPECT_NEAR(ChiSquareCdf(ChiSquareQuantile(p, dof), dof), p, 1e-11 + 1e-9 * (1 - p))
          << "dof " << dof << " p " << p;
}

TEST(ChiSquare, TwoDofCdfIsClosedForm) {
  for (double x : {0.01, 1.0, 5.0, 13.8155, 40.0})
    EXPECT_NEAR(ChiSquareCdf(x, 2), 1.0 - std::exp(-0.5 * x), 1e-14);
  EXPECT_EQ(ChiSquareCdf(-1.0, 2), 0.0);
}

TEST(ChiSquare, RejectsOutsideTheDomain) {
  EXPECT_THROW(ChiSquareQuantile(0.0, 2), std::invalid_argument);
  EXPECT_THROW(ChiSquareQuantile(1.0, 2), std::invalid_argument);
  EXPECT_THROW(ChiSquareQuantile(0.5, 0), std::invalid_argument);
  EXPECT_THROW(ChiSquareCdf(1.0, 0), std::invalid_argument);
}

}  // namespace
}  // namespace civnav
