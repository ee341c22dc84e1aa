// Single-frame solver: convergence, rank deficiency, gating, input validation.
#include "civnav/displacement/solver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <iostream>
#include <new>
#include <random>

#include <Eigen/Eigenvalues>

#include "test_util.h"

// Counts heap allocations, to check that Solve() does not allocate in its common path.
namespace {
std::atomic<long> g_allocations{0};
}  // namespace
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"  // malloc/free pairing is intended
#endif
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

namespace civnav::displacement {
namespace {

using testing::PaperStart;
using testing::PaperTruth;

SolverOptions Options(SolverOptions::Method method) {
  SolverOptions o;
  o.method = method;
  return o;
}

class SolverMethods : public ::testing::TestWithParam<SolverOptions::Method> {};

TEST_P(SolverMethods, NoiseFreeFromPaperStartConvergesWithinTenIterations) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  const Solver solver(g, Options(GetParam()));
  const Observation obs = PredictAll(g, PaperTruth(), 0.001);
  Vector6 est;
  const SolveSummary s = solver.Solve(obs, PaperStart(), &est);
  std::cout << s.BriefReport() << "\n";
  EXPECT_EQ(s.status, SolveStatus::kConverged) << s.BriefReport();
  EXPECT_LE(s.iterations, 10);  // the paper's target
  // Regression bound at what docs/displacement.md reports: GN 4 iterations, LM 6.
  EXPECT_LE(s.iterations, GetParam() == SolverOptions::Method::kGaussNewton ? 4 : 6);
  EXPECT_EQ(s.rank, 6);
  EXPECT_EQ(s.spots_used, 4);
  EXPECT_EQ(s.spots_rejected, 0);
  // Truth z equals the nominal distance, so the prior holds it exactly.
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(est[i], PaperTruth()[i], 1e-9) << "param " << i;
  EXPECT_GT(s.initial_cost, 1e5);
  EXPECT_LT(s.final_cost, 1e-12);
  EXPECT_TRUE(s.covariance.allFinite());
}

// Convergence rate from random starts within +-5 cm / +-10 mrad of the truth (noise-free).
TEST_P(SolverMethods, RandomStartsConverge) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  const Solver solver(g, Options(GetParam()));
  const Observation obs = PredictAll(g, PaperTruth(), 0.001);
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> dt(-0.05, 0.05), da(-0.01, 0.01);
  int ok = 0, max_iterations = 0;
  for (int trial = 0; trial < 100; ++trial) {
    Vector6 start = PaperTruth();
    for (int i = 0; i < 3; ++i) start[i] += dt(rng);
    for (int i = 3; i < 6; ++i) start[i] += da(rng);
    Vector6 est;
    const SolveSummary s = solver.Solve(obs, start, &est);
    if (s.status == SolveStatus::kConverged && (est - PaperTruth()).cwiseAbs().maxCoeff() < 1e-9) {
      ++ok;
      max_iterations = std::max(max_iterations, s.iterations);
    }
  }
  std::cout << (GetParam() == SolverOptions::Method::kGaussNewton ? "GN" : "LM")
            << " random starts: " << ok << "/100 converged, max iterations " << max_iterations
            << "\n";
  RecordProperty("converged_of_100", ok);
  EXPECT_GE(ok, 100);  // measured: 100/100 for both methods
  EXPECT_LE(max_iterations, GetParam() == SolverOptions::Method::kGaussNewton ? 4 : 6);
}

INSTANTIATE_TEST_SUITE_P(GaussNewtonAndLM, SolverMethods,
                         ::testing::Values(SolverOptions::Method::kGaussNewton,
                                           SolverOptions::Method::kLevenbergMarquardt));

TEST(Solver, SolveDoesNotAllocateInTheCommonPath) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  for (auto method :
       {SolverOptions::Method::kGaussNewton, SolverOptions::Method::kLevenbergMarquardt}) {
    const Solver solver(g, Options(method));
    Observation obs = PredictAll(g, PaperTruth(), 0.001);
    std::mt19937 rng(1);
    testing::AddUniformNoise(0.001, &rng, &obs);
    Vector6 est;
    const long before = g_allocations.load();
    const SolveSummary s = solver.Solve(obs, PaperStart(), &est);
    const long after = g_allocations.load();
    EXPECT_EQ(s.status, SolveStatus::kConverged);
    EXPECT_EQ(after - before, 0) << "heap allocations in Solve()";
  }
}

// The paper's Figure 6: the iterates from the paper's start reach the truth within 10 iterations,
// and the trace holds the start, every iterate and, last, the returned estimate.
TEST(Solver, TraceRecordsEveryIterateFromStartToEstimate) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  const Solver solver(g, Options(SolverOptions::Method::kGaussNewton));
  const Observation obs = PredictAll(g, PaperTruth(), 0.001);
  Vector6 est;
  std::vector<Vector6> trace;
  const SolveSummary s = solver.Solve(obs, PaperStart(), &est, &trace);
  ASSERT_EQ(s.status, SolveStatus::kConverged);
  ASSERT_GE(trace.size(), 2u);
  EXPECT_LE(trace.size(), 11u);
  EXPECT_EQ(trace.front(), PaperStart());
  EXPECT_EQ(trace.back(), est);
  EXPECT_LT((trace.back() - PaperTruth()).norm(), 1e-9);
  // The error in x falls monotonically after the first step.
  for (size_t k = 2; k < trace.size(); ++k)
    EXPECT_LE(std::abs(trace[k][kX] - 0.1), std::abs(trace[k - 1][kX] - 0.1) + 1e-15) << k;
}

TEST(Solver, FarStartLevenbergMarquardt) {
  // 1 m / 50 mrad away: LM must still find the truth.
  const ModuleGeometry g = ModuleGeometry::Paper();
  const Solver solver(g, Options(SolverOptions::Method::kLevenbergMarquardt));
  const Observation obs = PredictAll(g, PaperTruth(), 0.001);
  Vector6 start = PaperTruth();
  start += (Vector6() << 1.0, -1.0, 0.5, 0.05, -0.05, 0.05).finished();
  Vector6 est;
  const SolveSummary s = solver.Solve(obs, start, &est);
  EXPECT_EQ(s.status, SolveStatus::kConverged) << s.BriefReport();
  EXPECT_LT((est - PaperTruth()).cwiseAbs().maxCoeff(), 1e-9) << est.transpose();
}

TEST(Solver, OnlyScreenBIsRankDeficientButSolvesXYPsi) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  for (auto method :
       {SolverOptions::Method::kGaussNewton, SolverOptions::Method::kLevenbergMarquardt}) {
    const Solver solver(g, Options(method));
    Observation obs = PredictAll(g, PaperTruth(), 0.001);
    obs.spots.erase(obs.spots.begin(), obs.spots.begin() + 2);  // drop screen A
    ASSERT_EQ(obs.spots.size(), 2u);
    Vector6 est;
    const SolveSummary s = solver.Solve(obs, PaperStart(), &est);
    EXPECT_EQ(s.status, SolveStatus::kRankDeficient) << s.BriefReport();
    EXPECT_EQ(s.rank, 4);  // x, y, psi from the spots, z from the prior
    // Screen B's spots depend on theta, phi only at second order (~2e-7 m here): with theta, phi
    // held at the start, x and y absorb that much.
    EXPECT_NEAR(est[kX], PaperTruth()[kX], 1e-6);
    EXPECT_NEAR(est[kY], PaperTruth()[kY], 1e-6);
    EXPECT_NEAR(est[kPsi], PaperTruth()[kPsi], 1e-6);
    EXPECT_NEAR(est[kZ], 100.0, 1e-9);
    EXPECT_EQ(est[kTheta], 0.0);  // undetermined: left at the start
    EXPECT_EQ(est[kPhi], 0.0);
    EXPECT_TRUE(s.covariance.allFinite());
    EXPECT_TRUE(s.singular_values.allFinite());
    // Undetermined directions: huge but finite variance; determined ones: small.
    EXPECT_GT(s.covariance(kTheta, kTheta), 1e6);
    EXPECT_LT(s.covariance(kX, kX), 1e-4);
    EXPECT_NEAR(std::sqrt(s.covariance(kZ, kZ)), 0.05, 1e-6);
  }
}

TEST(Solver, OnlyScreenAIsRankDeficient) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  const Solver solver(g, SolverOptions{});
  Observation obs = PredictAll(g, PaperTruth(), 0.001);
  obs.spots.resize(2);  // screen A only
  Vector6 est;
  const SolveSummary s = solver.Solve(obs, PaperStart(), &est);
  EXPECT_EQ(s.status, SolveStatus::kRankDeficient) << s.BriefReport();
  // 4 spot rows + the prior: at most 5; x - z phi, y + z theta, psi and z are determined, and
  // the spots' separation (second order in the angles) weakly fixes a fifth combination.
  EXPECT_LE(s.rank, 5);
  std::cout << "screen A only: singular values " << s.singular_values.transpose() << "\n";
  EXPECT_NEAR(est[kPsi], PaperTruth()[kPsi], 1e-5);
  // What screen A determines: its spots are reproduced.
  EXPECT_LT(s.final_cost, 1e-12);
  EXPECT_TRUE(s.covariance.allFinite());
}

TEST(Solver, CovarianceIsInverseOfWhitenedNormalMatrix) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  SolverOptions o;
  const Solver solver(g, o);
  const Observation obs = PredictAll(g, PaperTruth(), 0.002);
  Vector6 est;
  const SolveSummary s = solver.Solve(obs, PaperStart(), &est);
  ASSERT_EQ(s.status, SolveStatus::kConverged);
  Matrix6 H = Matrix6::Zero();
  for (const Spot& spot : obs.spots) {
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 6> J;
    ASSERT_TRUE(PredictSpot(g, est, spot.screen, spot.laser, &uv, &J));
    H += J.transpose() * J / (0.002 * 0.002);
  }
  H(kZ, kZ) += 1.0 / (o.z_prior_sigma_m * o.z_prior_sigma_m);
  const Matrix6 C = H.inverse();
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      EXPECT_NEAR(s.covariance(i, j), C(i, j), 1e-6 * std::sqrt(C(i, i) * C(j, j)));
  // Singular values are those of the (unscaled) whitened Jacobian: each of their squares is an
  // eigenvalue of the H built here, in descending order (not only their sum, trace H).
  const Vector6 lambda = Eigen::SelfAdjointEigenSolver<Matrix6>(H).eigenvalues().reverse();
  for (int i = 0; i < 6; ++i)
    EXPECT_NEAR(s.singular_values[i] * s.singular_values[i], lambda[i], 1e-6 * lambda[i]) << i;
}

TEST(Solver, GateRejectsAnOutlierWithThreeLasersPerStation) {
  ModuleGeometry g = ModuleGeometry::Paper();
  g.lasers_a.push_back(Laser{{0.3, 0.8, 0}, {0, 0, 1}});
  g.lasers_b.push_back(Laser{{-0.3, 0.8, 0}, {0, 0, -1}});
  const Solver solver(g, SolverOptions{});
  std::mt19937 rng(5);
  int correct = 0;
  for (int trial = 0; trial < 50; ++trial) {
    Observation obs = PredictAll(g, PaperTruth(), 0.001 / std::sqrt(3.0));
    testing::AddUniformNoise(0.001, &rng, &obs);
    const int bad = trial % 6;
    obs.spots[bad].uv_m.y() += 0.02;  // 20 mm outlier
    std::shuffle(obs.spots.begin(), obs.spots.end(), rng);
    int bad_index = -1;
    for (size_t i = 0; i < obs.spots.size(); ++i) {
      Eigen::Vector2d uv;
      PredictSpot(g, PaperTruth(), obs.spots[i].screen, obs.spots[i].laser, &uv, nullptr);
      if ((uv - obs.spots[i].uv_m).norm() > 0.01) bad_index = static_cast<int>(i);
    }
    ASSERT_GE(bad_index, 0);
    Vector6 est;
    const SolveSummary s = solver.Solve(obs, PaperStart(), &est);
    ASSERT_EQ(s.status, SolveStatus::kConverged) << s.BriefReport();
    EXPECT_EQ(s.spots_used + s.spots_rejected, 6);
    if (s.spots_rejected == 1 && s.rejected_spot_indices[0] == bad_index) ++correct;
    EXPECT_LT(std::abs(est[kX] - PaperTruth()[kX]), 0.003);
  }
  std::cout << "gate rejected the outlier (and only it) in " << correct << "/50 frames\n";
  EXPECT_GE(correct, 48);
}

TEST(Solver, GateDisabledKeepsEverySpot) {
  ModuleGeometry g = ModuleGeometry::Paper();
  g.lasers_a.push_back(Laser{{0.3, 0.8, 0}, {0, 0, 1}});
  g.lasers_b.push_back(Laser{{-0.3, 0.8, 0}, {0, 0, -1}});
  SolverOptions o;
  o.gate_probability = 0;
  const Solver solver(g, o);
  Observation obs = PredictAll(g, PaperTruth(), 0.001);
  obs.spots[1].uv_m.x() += 0.05;
  Vector6 est;
  const SolveSummary s = solver.Solve(obs, PaperStart(), &est);
  EXPECT_EQ(s.spots_rejected, 0);
  EXPECT_EQ(s.spots_used, 6);
  EXPECT_GT(s.residual_rms, 0.005);
}

// Observation::spots may come in any order: rejected_spot_indices index into the caller's order
// (3+3 lasers, so the outlier is locatable), and the solution does not depend on it.
TEST(Solver, RejectedIndicesReferToTheCallersSpotOrder) {
  ModuleGeometry g = ModuleGeometry::Paper();
  g.lasers_a.push_back(Laser{{0.3, 0.8, 0}, {0, 0, 1}});
  g.lasers_b.push_back(Laser{{-0.3, 0.8, 0}, {0, 0, -1}});
  const Solver solver(g, SolverOptions{});
  std::mt19937 rng(77);
  Observation obs = PredictAll(g, PaperTruth(), testing::kSigma);
  testing::AddUniformNoise(testing::kA, &rng, &obs);
  obs.spots[4].uv_m.x() += 0.03;  // screen B, laser 1
  Vector6 first;
  solver.Solve(obs, PaperStart(), &first);
  std::vector<int> order = {0, 1, 2, 3, 4, 5};
  for (int trial = 0; trial < 6; ++trial) {
    std::shuffle(order.begin(), order.end(), rng);
    Observation shuffled;
    for (int i : order) shuffled.spots.push_back(obs.spots[i]);
    Vector6 est;
    const SolveSummary s = solver.Solve(shuffled, PaperStart(), &est);
    ASSERT_EQ(s.status, SolveStatus::kConverged) << s.BriefReport();
    ASSERT_EQ(s.rejected_spot_indices.size(), 1u);
    const Spot& rejected = shuffled.spots[s.rejected_spot_indices[0]];
    EXPECT_EQ(rejected.screen, Screen::kB);
    EXPECT_EQ(rejected.laser, 1);
    EXPECT_LT((est - first).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Solver, NanInputIsInvalidAndNeverProducesNan) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  const Solver solver(g, SolverOptions{});
  const Vector6 start = PaperStart();
  for (int c = 0; c < 7; ++c) {
    Observation obs = PredictAll(g, PaperTruth(), 0.001);
    Vector6 s0 = start;
    if (c == 0) obs.spots[2].uv_m.x() = NAN;
    if (c == 1) obs.spots[0].uv_m.y() = INFINITY;
    if (c == 2) obs.spots[1].sigma_m = NAN;
    if (c == 3) s0[kPhi] = NAN;
    if (c == 4) obs.spots[3].laser = 5;
    if (c == 5) obs.spots[1].sigma_m = 1e300;  // squares to Inf: would whiten to 0
    if (c == 6) obs.spots[1].sigma_m = -1e-3;
    Vector6 est = Vector6::Constant(-1);
    const SolveSummary s = solver.Solve(obs, s0, &est);
    EXPECT_EQ(s.status, SolveStatus::kInvalidInput) << c;
    EXPECT_TRUE(s.covariance.allFinite());
    if (c != 3) {
      EXPECT_TRUE(est.allFinite());
      EXPECT_EQ(est, start);
    }
    EXPECT_STRNE(s.message, "");
  }
  // A range without a distance meter, and duplicate spots, are invalid too.
  Observation obs = PredictAll(g, PaperTruth(), 0.001);
  obs.range_m = 100.0;
  Vector6 est;
  EXPECT_EQ(solver.Solve(obs, start, &est).status, SolveStatus::kInvalidInput);
  obs = PredictAll(g, PaperTruth(), 0.001);
  obs.spots.push_back(obs.spots[0]);
  EXPECT_EQ(solver.Solve(obs, start, &est).status, SolveStatus::kInvalidInput);
}

TEST(Solver, NoSpotsIsTooFewSpots) {
  const Solver solver(ModuleGeometry::Paper(), SolverOptions{});
  Vector6 est;
  const SolveSummary s = solver.Solve(Observation{}, PaperStart(), &est);
  EXPECT_EQ(s.status, SolveStatus::kTooFewSpots);
  EXPECT_EQ(est, PaperStart());
  EXPECT_TRUE(s.covariance.allFinite());
  EXPECT_EQ(std::string(ToString(s.status)), "TOO_FEW_SPOTS");
}

TEST(Solver, DivergedStartLeavesEstimateAtStart) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  const Solver solver(g, SolverOptions{});
  Vector6 start = PaperStart();
  start[kZ] = -100;  // screen B behind the lasers
  Vector6 est;
  const SolveSummary s = solver.Solve(PredictAll(g, PaperTruth(), 0.001), start, &est);
  EXPECT_EQ(s.status, SolveStatus::kDiverged);
  EXPECT_EQ(est, start);
  EXPECT_TRUE(s.covariance.allFinite());
}

TEST(Solver, DistanceMeterWithoutPriorDeterminesZ) {
  ModuleGeometry g = ModuleGeometry::Paper();
  g.distance_meter = DistanceMeter{};
  SolverOptions o;
  o.z_prior_sigma_m = 0;
  const Solver solver(g, o);
  Vector6 truth = PaperTruth();
  truth[kZ] = 100.37;
  Vector6 est;
  const SolveSummary s = solver.Solve(PredictAll(g, truth, 0.001), PaperStart(), &est);
  EXPECT_EQ(s.status, SolveStatus::kConverged) << s.BriefReport();
  EXPECT_LT((est - truth).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Solver, ConstructorRejectsBadGeometryAndOptions) {
  ModuleGeometry bad = ModuleGeometry::Paper();
  bad.lasers_a[0].direction = Eigen::Vector3d(0, 0, 3);
  EXPECT_THROW(Solver(bad, SolverOptions{}), std::invalid_argument);
  SolverOptions o;
  o.max_iterations = 0;
  EXPECT_THROW(Solver(ModuleGeometry::Paper(), o), std::invalid_argument);
  o = SolverOptions{};
  o.z_prior_sigma_m = 0;  // z unobservable with parallel beams and no meter
  try {
    Solver s(ModuleGeometry::Paper(), o);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("z_prior_sigma_m"), std::string::npos) << e.what();
  }
  Vector6 est;
  EXPECT_THROW(Solver(ModuleGeometry::Paper(), SolverOptions{}).Solve({}, PaperStart(), nullptr),
               std::invalid_argument);
  (void)est;
}

TEST(SolverOptions, ValidationMessagesNameOptionValueAndConstraint) {
  std::string error;
  EXPECT_TRUE(SolverOptions{}.IsValid(&error)) << error;
  struct Case {
    void (*mutate)(SolverOptions*);
    const char* name;
    const char* value;
  };
  const Case cases[] = {
      {[](SolverOptions* o) { o->max_iterations = -3; }, "max_iterations", "-3"},
      {[](SolverOptions* o) { o->step_tolerance = -1; }, "step_tolerance", "-1"},
      {[](SolverOptions* o) { o->rcond = 2; }, "rcond", "2"},
      {[](SolverOptions* o) { o->rcond = 0; }, "rcond", "0"},
      {[](SolverOptions* o) { o->z_prior_sigma_m = NAN; }, "z_prior_sigma_m", "nan"},
      {[](SolverOptions* o) { o->default_sigma_m = 0; }, "default_sigma_m", "0"},
      {[](SolverOptions* o) { o->gate_probability = 1; }, "gate_probability", "1"},
      {[](SolverOptions* o) { o->gate_probability = NAN; }, "gate_probability", "nan"},
      {[](SolverOptions* o) { o->lm_initial_lambda = -1e-3; }, "lm_initial_lambda", "-0.001"},
  };
  for (const Case& c : cases) {
    SolverOptions o;
    c.mutate(&o);
    error.clear();
    EXPECT_FALSE(o.IsValid(&error)) << c.name;
    EXPECT_NE(error.find(c.name), std::string::npos) << error;
    EXPECT_NE(error.find(c.value), std::string::npos) << error;
    EXPECT_NE(error.find("must"), std::string::npos) << error;
  }
}

}  // namespace
}  // namespace civnav::displacement
