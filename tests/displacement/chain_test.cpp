// Chains of modules (paper Fig. 4): composition, first-order covariance propagation, and a Monte
// Carlo check of the end station's error against the propagated covariance.
#include "civnav/displacement/chain.h"
#include "civnav/core/chi2.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "civnav/displacement/solver.h"
#include "test_util.h"

namespace civnav::displacement {
namespace {

using testing::PaperStart;
using testing::PaperTruth;

Eigen::Isometry3d Mount(double a, double b, double c, const Eigen::Vector3d& t) {
  Vector6 p;
  p << t, a, b, c;
  return toTransform(p);
}

TEST(Chain, IdentityModulesComposeToIdentity) {
  const std::vector<Vector6> poses(10, Vector6::Zero());
  const std::vector<Matrix6> covs(10, Matrix6::Zero());
  const std::vector<StationPose> s = ComposeChain(poses, covs, {});
  ASSERT_EQ(s.size(), 11u);
  for (const StationPose& st : s) {
    EXPECT_EQ(st.pose, Vector6::Zero());
    EXPECT_EQ(st.covariance, Matrix6::Zero());
  }
  // Identity modules with covariance: the translational variances simply add.
  const std::vector<Matrix6> unit(10, Matrix6::Identity() * 1e-6);
  const std::vector<StationPose> u = ComposeChain(poses, unit, {});
  EXPECT_NEAR(u[10].covariance(kX, kX), 10 * 1e-6, 1e-15);
  EXPECT_NEAR(u[10].covariance(kPsi, kPsi), 10 * 1e-6, 1e-15);
}

TEST(Chain, ComposesTransformsInOrder) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> t(-1, 1), a(-0.1, 0.1);
  std::vector<Vector6> poses;
  std::vector<Eigen::Isometry3d> mounts;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int k = 0; k < 5; ++k) {
    Vector6 p;
    p << t(rng), t(rng), 100 + t(rng), a(rng), a(rng), a(rng);
    poses.push_back(p);
    mounts.push_back(k == 0 ? Eigen::Isometry3d::Identity()
                            : Mount(a(rng), a(rng), a(rng), Eigen::Vector3d(t(rng), t(rng), 0)));
    T = T * mounts.back() * toTransform(p);
  }
  const auto s = ComposeChain(poses, std::vector<Matrix6>(5, Matrix6::Zero()), mounts);
  EXPECT_LT((s[5].pose - fromTransform(T)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_THROW(ComposeChain(poses, std::vector<Matrix6>(4), mounts), std::invalid_argument);
  mounts.pop_back();
  EXPECT_THROW(ComposeChain(poses, std::vector<Matrix6>(5), mounts), std::invalid_argument);
}

TEST(Chain, ComposeJacobiansMatchCentralDifferences) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> t(-50, 50), a(-0.5, 0.5);
  for (int trial = 0; trial < 100; ++trial) {
    Vector6 pa, pb;
    pa << t(rng), t(rng), t(rng), a(rng), a(rng), a(rng);
    pb << t(rng), t(rng), t(rng), a(rng), a(rng), a(rng);
    const Eigen::Isometry3d M = Mount(a(rng), a(rng), a(rng), Eigen::Vector3d(1, -2, 0.5));
    Matrix6 Ja, Jb;
    ComposePoses(pa, M, pb, &Ja, &Jb);
    for (int i = 0; i < 6; ++i) {
      const double h = i < 3 ? 1e-4 : 1e-6;
      Vector6 ap = pa, am = pa, bp = pb, bm = pb;
      ap[i] += h;
      am[i] -= h;
      bp[i] += h;
      bm[i] -= h;
      const Vector6 na =
          (ComposePoses(ap, M, pb, nullptr, nullptr) - ComposePoses(am, M, pb, nullptr, nullptr)) /
          (2 * h);
      const Vector6 nb =
          (ComposePoses(pa, M, bp, nullptr, nullptr) - ComposePoses(pa, M, bm, nullptr, nullptr)) /
          (2 * h);
      const double sa = std::max(1.0, na.cwiseAbs().maxCoeff());
      const double sb = std::max(1.0, nb.cwiseAbs().maxCoeff());
      EXPECT_LT((Ja.col(i) - na).cwiseAbs().maxCoeff() / sa, 1e-6)
          << "trial " << trial << " a" << i;
      EXPECT_LT((Jb.col(i) - nb).cwiseAbs().maxCoeff() / sb, 1e-6)
          << "trial " << trial << " b" << i;
    }
  }
}

// Ten modules measured independently (spots with +-1 mm uniform noise, per-module solves), then
// chained: the end station's error against its propagated covariance, over many runs.
TEST(Chain, TenModuleMonteCarloNeesConsistent) {
  constexpr int kModules = 10, kRuns = 400;
  const double sigma = testing::kSigma;
  const ModuleGeometry g = ModuleGeometry::Paper();
  const SolverOptions o;
  const Solver solver(g, o);
  std::mt19937 rng(2718);
  std::uniform_real_distribution<double> dt(-0.05, 0.05), da(-0.002, 0.002);
  std::normal_distribution<double> dz(0.0, o.z_prior_sigma_m);
  // A fixed chain layout: module truths near the paper's, small mount rotations.
  std::vector<Vector6> base(kModules);
  std::vector<Eigen::Isometry3d> mounts(kModules, Eigen::Isometry3d::Identity());
  for (int k = 0; k < kModules; ++k) {
    base[k] = PaperTruth();
    base[k][kX] += dt(rng);
    base[k][kY] += dt(rng);
    for (int i = 3; i < 6; ++i) base[k][i] += da(rng);
    if (k > 0) mounts[k] = Mount(da(rng), da(rng), da(rng), Eigen::Vector3d(dt(rng), dt(rng), 0));
  }
  double nees = 0;
  Vector6 sq = Vector6::Zero(), var = Vector6::Zero();
  for (int run = 0; run < kRuns; ++run) {
    std::vector<Vector6> truth = base, est(kModules);
    std::vector<Matrix6> cov(kModules);
    for (int k = 0; k < kModules; ++k) {
      truth[k][kZ] = 100.0 + dz(rng);  // the prior is true of z
      Observation obs = PredictAll(g, truth[k], sigma);
      testing::AddUniformNoise(testing::kA, &rng, &obs);
      const SolveSummary s = solver.Solve(obs, PaperStart(), &est[k]);
      ASSERT_EQ(s.status, SolveStatus::kConverged);
      cov[k] = s.covariance;
    }
    const auto chain = ComposeChain(est, cov, mounts);
    const auto chain_true =
        ComposeChain(truth, std::vector<Matrix6>(kModules, Matrix6::Zero()), mounts);
    const Vector6 e = chain[kModules].pose - chain_true[kModules].pose;
    nees += e.dot(chain[kModules].covariance.ldlt().solve(e));
    sq += e.cwiseAbs2();
    var += chain[kModules].covariance.diagonal();
  }
  const double lo = ChiSquareQuantile(0.025, 6 * kRuns), hi = ChiSquareQuantile(0.975, 6 * kRuns);
  std::printf("end station (10 modules): NEES mean %.3f, 95%% band [%.3f, %.3f]\n", nees / kRuns,
              lo / kRuns, hi / kRuns);
  const char* names[6] = {"x", "y", "z", "theta", "phi", "psi"};
  for (int i = 0; i < 6; ++i)
    std::printf("  %-6s RMSE %.4e  propagated sigma %.4e\n", names[i], std::sqrt(sq[i] / kRuns),
                std::sqrt(var[i] / kRuns));
  EXPECT_GT(nees, lo);
  EXPECT_LT(nees, hi);
}

}  // namespace
}  // namespace civnav::displacement
