// EKF tracking of the paper's disturbance x = 0.01 sin(0.1 t) sampled at 10 Hz with +-1 mm spot
// noise: lower RMSE in x than the per-frame solves, and a consistent covariance (NEES).
#include "civnav/displacement/ekf.h"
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

using testing::kA;
using testing::kSigma;
constexpr double kRateHz = 10.0;
constexpr int kSteps = 1200;  // 120 s, about two periods
constexpr double kQx = 2e-7;  // m^2/s: random walk covering the sinusoid's motion

Vector6 TruthAt(double t, double z) {
  Vector6 p = PaperTruth();
  p[kX] = 0.01 * std::sin(0.1 * t);
  p[kZ] = z;
  return p;
}

struct RunResult {
  double ekf_sq = 0, solve_sq = 0;
  int n = 0;
  double final_nees = 0;
  double mean_nis_per_dof = 0;
};

RunResult SimulateRun(unsigned seed) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  const Solver solver(g, SolverOptions{});
  EkfOptions eo;
  eo.process_noise_density << kQx, 0, 0, 0, 0, 0;
  DisplacementEkf ekf(g, eo);
  std::mt19937 rng(seed);
  // The unobserved z: drawn from the solver's prior, so that the prior is true.
  const double z = 100.0 + std::normal_distribution<double>(0.0, 0.05)(rng);
  RunResult r;
  double nis_sum = 0;
  int dof_sum = 0;
  for (int k = 0; k < kSteps; ++k) {
    const double t = k / kRateHz;
    const int64_t utime = static_cast<int64_t>(k * 1e6 / kRateHz);
    const Vector6 truth = TruthAt(t, z);
    Observation obs = PredictAll(g, truth, kSigma);
    testing::AddUniformNoise(kA, &rng, &obs);
    Vector6 est;
    const SolveSummary s = solver.Solve(obs, PaperStart(), &est);
    EXPECT_EQ(s.status, SolveStatus::kConverged);
    if (!ekf.initialized()) {
      ekf.Initialize(est, s.covariance, utime);  // first frame: the solver's estimate
      continue;
    }
    const DisplacementEkf::UpdateSummary u = ekf.Update(obs, utime);
    EXPECT_TRUE(u.accepted);
    EXPECT_EQ(u.dof, 8);
    nis_sum += u.nis;
    dof_sum += u.dof;
    if (t >= 10.0) {  // after a burn-in
      const double e = ekf.state()[kX] - truth[kX];
      r.ekf_sq += e * e;
      r.solve_sq += (est[kX] - truth[kX]) * (est[kX] - truth[kX]);
      ++r.n;
    }
    if (k == kSteps - 1) {
      const Vector6 e = ekf.state() - truth;
      r.final_nees = e.dot(ekf.covariance().ldlt().solve(e));
    }
  }
  r.mean_nis_per_dof = nis_sum / dof_sum;
  return r;
}

TEST(DisplacementEkf, TracksSinusoidBetterThanPerFrameSolves) {
  const RunResult r = SimulateRun(1);
  const double ekf = std::sqrt(r.ekf_sq / r.n), solve = std::sqrt(r.solve_sq / r.n);
  std::printf("x RMSE: EKF %.4f mm, per-frame solves %.4f mm (ratio %.3f); NIS/dof %.3f\n",
              ekf * 1e3, solve * 1e3, ekf / solve, r.mean_nis_per_dof);
  EXPECT_LT(ekf, 0.8 * solve);
  EXPECT_GT(r.mean_nis_per_dof, 0.8);
  EXPECT_LT(r.mean_nis_per_dof, 1.2);
}

// NEES at the last step of independent runs: the sum over M runs is chi2(6M) if consistent.
TEST(DisplacementEkf, NeesConsistentOverIndependentRuns) {
  constexpr int kRuns = 60;
  double nees = 0;
  for (int run = 0; run < kRuns; ++run) nees += SimulateRun(100 + run).final_nees;
  const double lo = ChiSquareQuantile(0.025, 6 * kRuns), hi = ChiSquareQuantile(0.975, 6 * kRuns);
  std::printf("final-step NEES mean over %d runs %.3f, 95%% band [%.3f, %.3f]\n", kRuns,
              nees / kRuns, lo / kRuns, hi / kRuns);
  EXPECT_GT(nees, lo);
  EXPECT_LT(nees, hi);
}

TEST(DisplacementEkf, InitialisesAtNominalAndRejectsBadInput) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  DisplacementEkf ekf(g, EkfOptions{});
  EXPECT_FALSE(ekf.initialized());
  Observation obs = PredictAll(g, PaperTruth(), kSigma);
  DisplacementEkf::UpdateSummary u = ekf.Update(obs, 1000);
  EXPECT_TRUE(ekf.initialized());
  EXPECT_TRUE(u.accepted);
  EXPECT_NEAR(ekf.state()[kX], 0.1, 0.01);
  EXPECT_NEAR(ekf.state()[kY], 1.02, 0.01);
  const Vector6 before = ekf.state();
  Observation bad = obs;
  bad.spots[0].uv_m.x() = NAN;
  u = ekf.Update(bad, 2000);
  EXPECT_FALSE(u.accepted);
  EXPECT_EQ(ekf.state(), before);
  EXPECT_EQ(ekf.utime(), 1000);
  u = ekf.Update(obs, 500);  // time going backwards
  EXPECT_FALSE(u.accepted);
  EXPECT_TRUE(ekf.state().allFinite());
  EXPECT_TRUE(ekf.covariance().allFinite());
  // A sigma whose square overflows would accept the spot through a zero gate distance and turn
  // the covariance into NaN for good: it is refused, and the state stays as it was.
  Observation huge = obs;
  huge.spots[1].sigma_m = 1e300;
  u = ekf.Update(huge, 3000);
  EXPECT_FALSE(u.accepted);
  EXPECT_EQ(ekf.state(), before);
  EXPECT_TRUE(ekf.covariance().allFinite());
  u = ekf.Update(obs, 4000);
  EXPECT_TRUE(u.accepted);
  EXPECT_TRUE(ekf.covariance().allFinite());
}

TEST(DisplacementEkf, GateRejectsAnOutlierSpot) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  DisplacementEkf ekf(g, EkfOptions{});
  Matrix6 P0 = Matrix6::Zero();
  P0.diagonal() << 1e-6, 1e-6, 2.5e-3, 1e-10, 1e-8, 1e-5;
  ekf.Initialize(PaperTruth(), P0, 0);
  Observation obs = PredictAll(g, PaperTruth(), kSigma);
  obs.spots[3].uv_m.y() += 0.05;
  const DisplacementEkf::UpdateSummary u = ekf.Update(obs, 100000);
  EXPECT_TRUE(u.accepted);
  EXPECT_EQ(u.status, DisplacementEkf::UpdateStatus::kUpdatedWithoutOutlier);
  ASSERT_EQ(u.rejected_spot_indices.size(), 1u);
  EXPECT_EQ(u.rejected_spot_indices[0], 3);
  EXPECT_EQ(u.spots_rejected, 1);
  EXPECT_EQ(u.spots_used, 3);
  EXPECT_EQ(u.dof, 6);
  EXPECT_LT((ekf.state() - PaperTruth()).head<2>().norm(), 1e-4);
}

TEST(EkfOptions, ValidationMessages) {
  std::string error;
  EXPECT_TRUE(EkfOptions{}.IsValid(&error)) << error;
  EkfOptions o;
  o.process_noise_density[kY] = -1;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("process_noise_density"), std::string::npos) << error;
  o = EkfOptions{};
  o.default_sigma_m = 0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("default_sigma_m"), std::string::npos) << error;
  o = EkfOptions{};
  o.initial_sigma[kZ] = 0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("initial_sigma"), std::string::npos) << error;
  EXPECT_THROW(DisplacementEkf(ModuleGeometry::Paper(), o), std::invalid_argument);
  o = EkfOptions{};
  o.gate_probability = 1.0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("gate_probability"), std::string::npos) << error;
  o.gate_probability = 0.0;  // disables the test
  EXPECT_TRUE(o.IsValid(&error)) << error;
}

}  // namespace
}  // namespace civnav::displacement
