#include "civnav/eval/scoring.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>

namespace civnav::eval {
namespace {

// A covariance like a parallel-beam solve's: z loose, theta and phi tied to z.
Matrix6 Covariance() {
  Eigen::Matrix<double, 6, 6> a;
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, 1);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) a(i, j) = n(rng);
  Matrix6 c = a * a.transpose() + 0.1 * Matrix6::Identity();
  return c;
}

TEST(Scoring, NeesOfADiagonalCovariance) {
  Vector6 e = Vector6::Zero();
  e[0] = 1;
  e[5] = 3;
  Matrix6 c = Matrix6::Identity();
  c(0, 0) = 4;
  c(5, 5) = 9;
  EXPECT_DOUBLE_EQ(Nees(e, c), 0.25 + 1.0);
  // z uncorrelated: conditioning on it changes nothing.
  EXPECT_DOUBLE_EQ(NeesGivenZ(e, c), 1.25);
  e[2] = 5;
  EXPECT_DOUBLE_EQ(Nees(e, c), 26.25);
  EXPECT_DOUBLE_EQ(NeesGivenZ(e, c), 1.25);
}

TEST(Scoring, NeesGivenZIsTheSixDofNeesWhenZsErrorIsZero) {
  // e^T C^-1 e with e_z = 0 is e_5^T (C^-1)_55 e_5, and (C^-1)_55 is the Schur complement's
  // inverse: the two must agree to rounding for any e_5.
  const Matrix6 c = Covariance();
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0, 1);
  for (int k = 0; k < 20; ++k) {
    Vector6 e;
    for (int i = 0; i < 6; ++i) e[i] = n(rng);
    e[2] = 0;
    EXPECT_NEAR(NeesGivenZ(e, c), Nees(e, c), 1e-9 * Nees(e, c)) << k;
  }
}

TEST(Scoring, MeanNeesOfConsistentErrorsFallsInItsBand) {
  const Matrix6 c = Covariance();
  const Matrix6 L = c.llt().matrixL();
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  ErrorStats s("solve");
  constexpr int kN = 4000;
  for (int k = 0; k < kN; ++k) {
    Vector6 w;
    for (int i = 0; i < 6; ++i) w[i] = n(rng);
    s.Add(0.1 * k, L * w, c);
  }
  const auto b6 = NeesBand(6, kN, 0.999);
  const auto b5 = NeesBand(5, kN, 0.999);
  EXPECT_GT(s.MeanNees(), b6.first);
  EXPECT_LT(s.MeanNees(), b6.second);
  EXPECT_GT(s.MeanNeesGivenZ(), b5.first);
  EXPECT_LT(s.MeanNeesGivenZ(), b5.second);
  // Twice the error: four times the NEES, far out of the band.
  ErrorStats big("bad");
  for (size_t k = 0; k < s.n(); ++k) big.Add(0, 2 * s.errors()[k], c);
  EXPECT_GT(big.MeanNees(), b6.second);
}

TEST(Scoring, BandsAreChiSquareQuantiles) {
  // chi-square(2): quantile(p) = -2 ln(1 - p).
  const auto b = NeesBand(2, 1, 0.95);
  EXPECT_NEAR(b.first, -2 * std::log(0.975), 1e-9);
  EXPECT_NEAR(b.second, -2 * std::log(0.025), 1e-9);
  // Mean of 10 values of 5 dof: chi-square(50) / 10; tables: 32.357 and 71.420.
  const auto b50 = NeesBand(5, 10, 0.95);
  EXPECT_NEAR(b50.first, 3.2357, 1e-4);
  EXPECT_NEAR(b50.second, 7.1420, 1e-4);
  EXPECT_THROW(NeesBand(5, 0), std::invalid_argument);
  EXPECT_THROW(NeesBand(0, 3), std::invalid_argument);
  EXPECT_THROW(NeesBand(5, 3, 1.0), std::invalid_argument);
}

TEST(Scoring, ErrorStatsAccumulate) {
  ErrorStats s("station 3");
  EXPECT_TRUE(std::isnan(s.Rmse(0)));
  EXPECT_TRUE(std::isnan(s.MeanNees()));
  Matrix6 c = Matrix6::Identity() * 4;
  Vector6 e = Vector6::Zero();
  e[1] = 3;
  s.Add(1.0, e, c);
  e[1] = -1;
  c(1, 1) = 16;
  s.Add(2.0, e, c);
  EXPECT_EQ(s.name(), "station 3");
  EXPECT_EQ(s.n(), 2u);
  EXPECT_DOUBLE_EQ(s.Rmse(1), std::sqrt(5.0));
  EXPECT_DOUBLE_EQ(s.MeanError(1), 1.0);
  EXPECT_DOUBLE_EQ(s.RmsSigma(1), std::sqrt(10.0));
  EXPECT_DOUBLE_EQ(s.Rmse(0), 0.0);
  EXPECT_DOUBLE_EQ(s.MeanNees(), (9.0 / 4 + 1.0 / 16) / 2);
  ASSERT_EQ(s.sigmas().size(), 2u);
  EXPECT_DOUBLE_EQ(s.sigmas()[1][1], 4.0);
  EXPECT_EQ(s.t_s(), (std::vector<double>{1.0, 2.0}));
}

}  // namespace
}  // namespace civnav::eval
