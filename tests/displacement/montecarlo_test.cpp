// Monte Carlo of the single-frame solver with the paper's +-1 mm uniform spot noise: RMSE against
// the Cramer-Rao-like bound sigma^2 (J^T J)^-1 and consistency (NEES) of the reported covariance.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cstdio>
#include <random>

#include "civnav/core/chi2.h"
#include "civnav/displacement/solver.h"
#include "test_util.h"

namespace civnav::displacement {
namespace {

using testing::PaperStart;
using testing::PaperTruth;

using testing::kA;
using testing::kSigma;
constexpr int kFrames = 2000;
const char* kNames[6] = {"x", "y", "z", "theta", "phi", "psi"};

// z held at its prior: the truth is at the nominal distance, so z's error is zero and the NEES is
// taken over the five parameters the spots determine (x, y, theta, phi, psi), from the marginal of
// the reported covariance.
TEST(MonteCarlo, RmseWithinBoundAndNeesConsistentWithZAtPrior) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  const SolverOptions o;
  const Solver solver(g, o);
  Matrix6 bound;
  ASSERT_TRUE(CovarianceAt(g, o, PredictAll(g, PaperTruth(), kSigma), PaperTruth(), &bound, nullptr,
                           nullptr));
  const int det[5] = {kX, kY, kTheta, kPhi, kPsi};
  std::mt19937 rng(31337);
  Vector6 sq = Vector6::Zero();
  double nees_sum = 0;
  int n = 0;
  for (int f = 0; f < kFrames; ++f) {
    Observation obs = PredictAll(g, PaperTruth(), kSigma);
    testing::AddUniformNoise(kA, &rng, &obs);
    Vector6 est;
    const SolveSummary s = solver.Solve(obs, PaperStart(), &est);
    ASSERT_EQ(s.status, SolveStatus::kConverged) << s.BriefReport();
    const Vector6 e = est - PaperTruth();
    sq += e.cwiseAbs2();
    Eigen::Matrix<double, 5, 5> C5;
    Eigen::Matrix<double, 5, 1> e5;
    for (int i = 0; i < 5; ++i) {
      e5[i] = e[det[i]];
      for (int j = 0; j < 5; ++j) C5(i, j) = s.covariance(det[i], det[j]);
    }
    nees_sum += e5.dot(C5.ldlt().solve(e5));
    ++n;
  }
  const Vector6 rmse = (sq / n).cwiseSqrt();
  std::printf("%-6s %14s %14s %8s\n", "param", "RMSE", "bound", "ratio");
  for (int i = 0; i < 6; ++i) {
    const double b = std::sqrt(bound(i, i));
    std::printf("%-6s %14.6e %14.6e %8.3f\n", kNames[i], rmse[i], b, rmse[i] / b);
    if (i == kZ) {
      EXPECT_LT(rmse[i], 1e-4 * b);  // held by the prior (A spots move with z only via tan(phi))
    } else {
      EXPECT_LE(rmse[i], 1.25 * b) << kNames[i];
      EXPECT_GE(rmse[i], 0.75 * b) << kNames[i];  // and not suspiciously good
    }
  }
  const double lo = ChiSquareQuantile(0.025, 5 * n), hi = ChiSquareQuantile(0.975, 5 * n);
  std::printf("NEES (5 dof) mean %.4f, 95%% band of the mean [%.4f, %.4f]\n", nees_sum / n, lo / n,
              hi / n);
  EXPECT_GT(nees_sum, lo);
  EXPECT_LT(nees_sum, hi);
}

// z drawn from its prior N(nominal, z_prior_sigma^2): the prior is then a true statement about z,
// and the full 6-dof NEES must be consistent.
TEST(MonteCarlo, SixDofNeesConsistentWithZDrawnFromPrior) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  const SolverOptions o;
  const Solver solver(g, o);
  std::mt19937 rng(4242);
  std::normal_distribution<double> dz(0.0, o.z_prior_sigma_m);
  double nees_sum = 0, z_sq = 0;
  for (int f = 0; f < kFrames; ++f) {
    Vector6 truth = PaperTruth();
    truth[kZ] += dz(rng);
    Observation obs = PredictAll(g, truth, kSigma);
    testing::AddUniformNoise(kA, &rng, &obs);
    Vector6 est;
    const SolveSummary s = solver.Solve(obs, PaperStart(), &est);
    ASSERT_EQ(s.status, SolveStatus::kConverged) << s.BriefReport();
    const Vector6 e = est - truth;
    z_sq += e[kZ] * e[kZ];
    nees_sum += e.dot(s.covariance.ldlt().solve(e));
  }
  const double lo = ChiSquareQuantile(0.025, 6 * kFrames),
               hi = ChiSquareQuantile(0.975, 6 * kFrames);
  std::printf("NEES (6 dof) mean %.4f, 95%% band of the mean [%.4f, %.4f]; z RMSE %.4f m\n",
              nees_sum / kFrames, lo / kFrames, hi / kFrames, std::sqrt(z_sq / kFrames));
  EXPECT_GT(nees_sum, lo);
  EXPECT_LT(nees_sum, hi);
  EXPECT_LE(std::sqrt(z_sq / kFrames), 1.25 * o.z_prior_sigma_m);
}

}  // namespace
}  // namespace civnav::displacement
