#include "civnav/displacement/module_tracker.h"

#include <gtest/gtest.h>

#include <random>

#include "civnav/displacement/chain.h"
#include "civnav/displacement/kinematics.h"

namespace civnav::displacement {
namespace {

const Vector6 kTruth = (Vector6() << 0.1, 1.02, 100, 0.001, 0.002, 0.003).finished();
const Vector6 kStart = (Vector6() << 0, 0, 100, 0, 0, 0).finished();
constexpr double kA = 0.001;  // the paper's noise: uniform on [-1 mm, 1 mm]

Observation Noisy(const Vector6& P, std::mt19937* rng) {
  Observation o = PredictAll(ModuleGeometry::Paper(), P, kA / std::sqrt(3.0));
  std::uniform_real_distribution<double> u(-kA, kA);
  for (auto& s : o.spots) s.uv_m += Eigen::Vector2d(u(*rng), u(*rng));
  return o;
}

SolverOptions PaperSolver() {
  SolverOptions o;
  o.z_prior_sigma_m = 0.05;
  return o;
}

TEST(ModuleTracker, StartsFromTheLastUsableSolveAndFallsBackAfterFailures) {
  EkfOptions ekf;
  ModuleTracker t(ModuleGeometry::Paper(), kStart, PaperSolver(), &ekf);
  std::mt19937 rng(3);
  auto step = t.Process(Noisy(kTruth, &rng), 0);
  ASSERT_TRUE(step.finite);
  ASSERT_TRUE(step.usable) << step.solve.BriefReport();
  EXPECT_TRUE(t.has_estimate());
  EXPECT_EQ(t.start(), step.estimate);
  EXPECT_TRUE(step.tracked);  // the EKF starts at the first converged solve
  EXPECT_FALSE(step.ekf_update.has_value());
  const Vector6 good = step.estimate;
  for (int k = 1; k <= ModuleTracker::kMaxFailedSolves; ++k) {
    step = t.Process(Observation{}, 100000 * k);  // no spot: the solve fails
    EXPECT_FALSE(step.usable);
    EXPECT_EQ(t.failed_solves(), k);
    if (k < ModuleTracker::kMaxFailedSolves) {
      EXPECT_EQ(t.start(), good) << k;
      EXPECT_TRUE(t.has_estimate());
    }
  }
  EXPECT_EQ(t.start(), kStart);  // back to the configured start
  EXPECT_FALSE(t.has_estimate());
  step = t.Process(Noisy(kTruth, &rng), 500000);
  EXPECT_TRUE(step.usable);
  EXPECT_EQ(t.failed_solves(), 0);
}

// An unresolved outlier (one coordinate 20 mm off: with 2+2 parallel lasers it cannot be
// located) is not used, neither as the next start nor for the chain, but the solve converged:
// it is no failure of the start, so any number of them in a row keeps the last usable start. The
// EKF, whose prediction gives every spot redundancy, locates the bad spot and updates without it.
TEST(ModuleTracker, UnresolvedOutliersAreNotUsedAndDoNotResetTheStart) {
  EkfOptions ekf;
  ModuleTracker t(ModuleGeometry::Paper(), kStart, PaperSolver(), &ekf);
  std::mt19937 rng(4);
  auto step = t.Process(Noisy(kTruth, &rng), 0);
  ASSERT_TRUE(step.usable) << step.solve.BriefReport();
  const Vector6 good = step.estimate;
  for (int k = 1; k <= 2 * ModuleTracker::kMaxFailedSolves; ++k) {
    Observation bad = Noisy(kTruth, &rng);
    bad.spots[k % bad.spots.size()].uv_m.x() += 0.020;
    step = t.Process(bad, 100000 * k);
    EXPECT_EQ(step.solve.status, SolveStatus::kUnresolvedOutlier) << k;
    EXPECT_FALSE(step.usable);
    EXPECT_EQ(t.failed_solves(), 0);
    EXPECT_EQ(t.start(), good);
    EXPECT_TRUE(t.has_estimate());
    ASSERT_TRUE(step.ekf_update.has_value());
    EXPECT_EQ(step.ekf_update->status, DisplacementEkf::UpdateStatus::kUpdatedWithoutOutlier) << k;
    ASSERT_EQ(step.ekf_update->rejected_spot_indices.size(), 1u);
    EXPECT_EQ(step.ekf_update->rejected_spot_indices[0], static_cast<int>(k % bad.spots.size()));
  }
}

TEST(ModuleTracker, TheEkfStartsAgainAfterAJumpItCannotFollow) {
  EkfOptions ekf;
  ekf.process_noise_density << 1e-5, 1e-5, 0, 1e-9, 1e-9, 1e-6;
  ModuleTracker t(ModuleGeometry::Paper(), kStart, PaperSolver(), &ekf);
  std::mt19937 rng(5);
  int64_t utime = 0;
  for (int k = 0; k < 10; ++k, utime += 100000)
    ASSERT_TRUE(t.Process(Noisy(kTruth, &rng), utime).tracked);
  Vector6 moved = kTruth;
  moved[kY] += 0.05;  // a 5 cm settlement: far outside the EKF's gate
  for (int k = 1; k <= ModuleTracker::kMaxFailedUpdates; ++k, utime += 100000) {
    const auto step = t.Process(Noisy(moved, &rng), utime);
    ASSERT_TRUE(step.usable);
    ASSERT_TRUE(step.ekf_update.has_value());
    EXPECT_FALSE(step.ekf_update->accepted);
    EXPECT_EQ(step.ekf_restarted, k == ModuleTracker::kMaxFailedUpdates) << k;
  }
  EXPECT_EQ(t.failed_updates(), 0);
  EXPECT_NEAR(t.ekf()->state()[kY], moved[kY], 0.002);
  const auto step = t.Process(Noisy(moved, &rng), utime);
  EXPECT_TRUE(step.ekf_update->accepted);  // and follows the structure again
}

TEST(ModuleTracker, WithoutEkfNothingIsTracked) {
  ModuleTracker t(ModuleGeometry::Paper(), kStart, PaperSolver(), nullptr);
  std::mt19937 rng(7);
  const auto step = t.Process(Noisy(kTruth, &rng), 0);
  EXPECT_TRUE(step.usable);
  EXPECT_FALSE(step.tracked);
  EXPECT_EQ(t.ekf(), nullptr);
}

// Station B's second laser toed in, so that at a strongly rotated start its beam misses screen A
// while the first still meets it.
ModuleGeometry ToedIn(double distance) {
  ModuleGeometry g = ModuleGeometry::Paper();
  g.nominal_distance_m = distance;
  g.lasers_b[1].direction = Eigen::Vector3d(0, 0.5, -std::sqrt(0.75));
  return g;
}

TEST(ModuleTracker, ALaserWhoseBeamMissesIsLeftOutOfTheAssignment) {
  Vector6 start = kStart;
  start[kTheta] = 1.2;  // about 69 degrees
  const ModuleGeometry g = ToedIn(100);
  Eigen::Vector2d uv;
  ASSERT_TRUE(PredictSpot(g, start, Screen::kA, 0, &uv, nullptr));
  ASSERT_FALSE(PredictSpot(g, start, Screen::kA, 1, &uv, nullptr));  // the case under test
  SolverOptions so = PaperSolver();
  ModuleTracker t(g, start, so, nullptr);
  LaserPrediction p;
  std::string why;
  // Before the first solve: one detection per laser that is predicted, moved onto it.
  ASSERT_TRUE(t.PredictForAssignment(Screen::kA, {Eigen::Vector2d(0.3, 0.2)}, &p, &why)) << why;
  ASSERT_EQ(p.lasers, std::vector<int>{0});
  ASSERT_EQ(p.uv_m.size(), 1u);
  EXPECT_TRUE(p.uv_m[0].allFinite());
  EXPECT_NEAR((p.uv_m[0] - Eigen::Vector2d(0.3, 0.2)).norm(), 0.0, 1e-12);
  EXPECT_FALSE(t.PredictForAssignment(
      Screen::kA, {Eigen::Vector2d(0.3, 0.2), Eigen::Vector2d(0.3, 0.1)}, &p, &why));
  EXPECT_EQ(why, "2 spots for 1 lasers before the first solve");
}

TEST(ModuleTracker, PredictionsUseTheModulesOwnGeometryAndTheCentroidShift) {
  // Two modules that differ only in their distance: with toed-in beams their patterns differ.
  for (double distance : {50.0, 100.0}) {
    const ModuleGeometry g = ToedIn(distance);
    Vector6 start = kStart;
    start[kZ] = distance;
    ModuleTracker t(g, start, PaperSolver(), nullptr);
    std::vector<Eigen::Vector2d> own(2);
    for (int i = 0; i < 2; ++i) ASSERT_TRUE(PredictSpot(g, start, Screen::kA, i, &own[i], nullptr));
    const std::vector<Eigen::Vector2d> detected = {own[0] + Eigen::Vector2d(0.01, 0.02),
                                                   own[1] + Eigen::Vector2d(0.01, 0.02)};
    LaserPrediction p;
    std::string why;
    ASSERT_TRUE(t.PredictForAssignment(Screen::kA, detected, &p, &why));
    ASSERT_EQ(p.lasers, (std::vector<int>{0, 1}));
    for (int i = 0; i < 2; ++i) EXPECT_NEAR((p.uv_m[i] - detected[i]).norm(), 0, 1e-12) << distance;
  }
  // After a usable solve the prediction is at the estimate, unshifted, and needs no count.
  ModuleTracker t(ModuleGeometry::Paper(), kStart, PaperSolver(), nullptr);
  std::mt19937 rng(9);
  ASSERT_TRUE(t.Process(Noisy(kTruth, &rng), 0).usable);
  LaserPrediction p;
  std::string why;
  ASSERT_TRUE(t.PredictForAssignment(Screen::kB, {}, &p, &why));
  ASSERT_EQ(p.uv_m.size(), 2u);
  Eigen::Vector2d at_estimate;
  ASSERT_TRUE(
      PredictSpot(ModuleGeometry::Paper(), t.start(), Screen::kB, 1, &at_estimate, nullptr));
  EXPECT_EQ(p.uv_m[1], at_estimate);
}

TEST(EpochGrouper, GroupsOneSolveOfEveryModuleAndAbandonsIncompleteEpochs) {
  EpochGrouper g(3, 20000);
  const Matrix6 C = Matrix6::Identity();
  std::optional<int64_t> abandoned;
  Vector6 p = Vector6::Zero();
  EXPECT_FALSE(g.Add(1000, 0, p, C, &abandoned));
  p[kX] = 1;
  EXPECT_FALSE(g.Add(3000, 2, p, C, &abandoned));
  p[kX] = 2;
  const auto e = g.Add(15000, 1, p, C, &abandoned);
  ASSERT_TRUE(e.has_value());
  EXPECT_FALSE(abandoned);
  EXPECT_EQ(e->utime, 1000);
  EXPECT_EQ(e->poses[1][kX], 2);
  EXPECT_EQ(e->poses[2][kX], 1);
  // A second solve of module 0 before the others: the open epoch is abandoned.
  EXPECT_FALSE(g.Add(100000, 0, p, C, &abandoned));
  EXPECT_FALSE(g.Add(110000, 0, p, C, &abandoned));
  EXPECT_EQ(abandoned, std::optional<int64_t>(100000));
  // Beyond the window: abandoned again.
  EXPECT_FALSE(g.Add(130001, 1, p, C, &abandoned));
  EXPECT_EQ(abandoned, std::optional<int64_t>(110000));
  EXPECT_EQ(g.abandoned(), 2);
  EXPECT_FALSE(g.Add(140000, 0, p, C, &abandoned));
  EXPECT_TRUE(g.Add(150000, 2, p, C, &abandoned).has_value());
  EXPECT_EQ(g.abandoned(), 2);
  EXPECT_THROW(g.Add(0, 3, p, C), std::out_of_range);
  EXPECT_THROW(EpochGrouper(0, 1), std::invalid_argument);
}

Vector6 RandomPose(std::mt19937* rng) {
  std::uniform_real_distribution<double> t(-2, 2), a(-0.6, 0.6);
  return (Vector6() << t(*rng), t(*rng), t(*rng) + 100, a(*rng), a(*rng), a(*rng)).finished();
}

TEST(StationDisplacement, JacobiansMatchNumericalDerivatives) {
  std::mt19937 rng(13);
  constexpr double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const Vector6 ref = RandomPose(&rng), now = RandomPose(&rng);
    Matrix6 Jr, Jn;
    DisplacementBetween(ref, now, &Jr, &Jn);
    for (int i = 0; i < 6; ++i) {
      Vector6 dp = Vector6::Zero();
      dp[i] = h;
      const Vector6 nr = (DisplacementBetween(ref + dp, now, nullptr, nullptr) -
                          DisplacementBetween(ref - dp, now, nullptr, nullptr)) /
                         (2 * h);
      const Vector6 nn = (DisplacementBetween(ref, now + dp, nullptr, nullptr) -
                          DisplacementBetween(ref, now - dp, nullptr, nullptr)) /
                         (2 * h);
      EXPECT_LT((Jr.col(i) - nr).cwiseAbs().maxCoeff(), 1e-7) << trial << " ref " << i;
      EXPECT_LT((Jn.col(i) - nn).cwiseAbs().maxCoeff(), 1e-7) << trial << " now " << i;
    }
  }
}

TEST(StationDisplacement, IsTheRelativeRotationAndTheTranslationChange) {
  Vector6 ref = Vector6::Zero();
  ref[kPsi] = 0.4;
  ref[kX] = 1;
  Vector6 now = ref;
  EXPECT_LT(DisplacementBetween(ref, now, nullptr, nullptr).norm(), 1e-15);
  now[kX] = 1.003;
  now[kPsi] = 0.41;
  const Vector6 d = DisplacementBetween(ref, now, nullptr, nullptr);
  EXPECT_NEAR(d[kX], 0.003, 1e-15);
  EXPECT_NEAR(d[kPsi], 0.01, 1e-12);
  EXPECT_NEAR(d[kTheta], 0.0, 1e-15);
}

TEST(StationDisplacement, CovarianceMatchesMonteCarloWhereTheAbsoluteSumDoesNot) {
  // The station turned by 90 degrees about z: its absolute theta uncertainty is a rotation
  // about the reference's y axis, i.e. in dphi of the relative rotation, not in dtheta.
  StationPose ref, now;
  ref.pose << 0.5, 0.2, 100, 0.0, 0.0, M_PI / 2;
  now.pose = ref.pose;
  now.pose[kX] += 0.002;
  const Vector6 sigma = (Vector6() << 1e-3, 2e-3, 5e-2, 1e-2, 1e-4, 1e-4).finished();
  ref.covariance = sigma.cwiseAbs2().asDiagonal();
  now.covariance = ref.covariance;
  const StationPose d = StationDisplacement(ref, now);
  std::mt19937 rng(17);
  std::normal_distribution<double> n(0, 1);
  constexpr int kSamples = 20000;
  Matrix6 S = Matrix6::Zero();
  for (int k = 0; k < kSamples; ++k) {
    Vector6 er, en;
    for (int i = 0; i < 6; ++i) er[i] = sigma[i] * n(rng), en[i] = sigma[i] * n(rng);
    const Vector6 e = DisplacementBetween(ref.pose + er, now.pose + en, nullptr, nullptr) - d.pose;
    S += e * e.transpose();
  }
  S /= kSamples;
  for (int i = 0; i < 6; ++i) {
    const double propagated = d.covariance(i, i);
    EXPECT_NEAR(S(i, i) / propagated, 1.0, 0.05) << i;
  }
  // The old rule (C_ref + C_now) puts the 1e-2 rad into dtheta; the truth has it in dphi.
  const Matrix6 old = ref.covariance + now.covariance;
  EXPECT_GT(old(kTheta, kTheta) / S(kTheta, kTheta), 100.0);
  EXPECT_LT(old(kPhi, kPhi) / S(kPhi, kPhi), 0.01);
}

}  // namespace
}  // namespace civnav::displacement
