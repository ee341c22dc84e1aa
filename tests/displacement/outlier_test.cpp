// Consistency test, outliers and truncation (issue 5, items 1 and 4): frames written out by hand,
// a seeded Monte-Carlo (the one of bench/displacement/outlier_montecarlo.cpp, fewer frames), the
// column-scaled truncation rule and Levenberg-Marquardt's stuck status.
#include <gtest/gtest.h>

#include <cstdio>

#include <Eigen/SVD>

#include "outlier_montecarlo.h"
#include "test_util.h"

namespace civnav::displacement {
namespace {

namespace mc = montecarlo;

// The pose of the hand-written frames: a pure translation, so every spot is known exactly.
Vector6 HandPose() { return (Vector6() << 0.1, 0.2, 100, 0, 0, 0).finished(); }
Vector6 Start() { return (Vector6() << 0, 0, 100, 0, 0, 0).finished(); }
// The 99.9% bound of the error on the determined directions (outlier_montecarlo.h).
double Bound() { return ChiSquareQuantile(0.999, 5); }

// Spots of the paper's layout at HandPose(), worked out by hand: with R = I a B laser at (0, Y)
// hits screen A at (x, y + Y), an A laser at (0, Y) hits screen B at (-x, Y - y); then each
// coordinate is moved by a hand-picked noise of at most 0.6 mm.
Observation PaperHandFrame() {
  Observation obs;
  const double sigma = mc::NoiseSigma();
  obs.spots = {
      {Screen::kA, 0, {0.1004, 1.1997}, sigma},   // exact (0.1, 1.2)
      {Screen::kA, 1, {0.0998, 1.1003}, sigma},   // exact (0.1, 1.1)
      {Screen::kB, 0, {-0.1002, 0.8005}, sigma},  // exact (-0.1, 0.8)
      {Screen::kB, 1, {-0.0995, 0.6998}, sigma},  // exact (-0.1, 0.7)
  };
  return obs;
}

// The 3+3 layout adds a B laser at (-0.3, 0.8) -> screen A (x - 0.3, y + 0.8) = (-0.2, 1.0) and
// an A laser at (0.3, 0.8) -> screen B (0.3 - x, 0.8 - y) = (0.2, 0.6).
Observation ThreeHandFrame() {
  Observation obs = PaperHandFrame();
  const double sigma = mc::NoiseSigma();
  obs.spots.push_back({Screen::kA, 2, {-0.2003, 1.0002}, sigma});
  obs.spots.push_back({Screen::kB, 2, {0.2001, 0.5996}, sigma});
  return obs;
}

TEST(HandFrames, CleanFramesAreConsistent) {
  for (mc::Layout layout : {mc::Layout::kPaper, mc::Layout::kThreePerStation}) {
    const ModuleGeometry g = mc::MakeGeometry(layout);
    const Observation obs = layout == mc::Layout::kPaper ? PaperHandFrame() : ThreeHandFrame();
    // The hand-written values are those of the kinematics, to the noise added.
    for (const Spot& s : obs.spots) {
      Eigen::Vector2d uv;
      ASSERT_TRUE(PredictSpot(g, HandPose(), s.screen, s.laser, &uv, nullptr));
      EXPECT_LT((uv - s.uv_m).cwiseAbs().maxCoeff(), 6.1e-4) << mc::Name(layout);
    }
    Vector6 est;
    const SolveSummary s = Solver(g, SolverOptions{}).Solve(obs, Start(), &est);
    EXPECT_EQ(s.status, SolveStatus::kConverged) << s.BriefReport();
    EXPECT_TRUE(s.tested);
    EXPECT_EQ(s.redundancy, layout == mc::Layout::kPaper ? 3 : 7);
    EXPECT_LE(s.test_statistic, s.test_threshold);
    EXPECT_TRUE(s.rejected_spot_indices.empty());
  }
}

// Every coordinate of every spot, in turn, 20 mm off: never reported usable with the bad spot in.
TEST(HandFrames, OneCoordinateOffBy20mmIsNeverReportedGood) {
  for (mc::Layout layout : {mc::Layout::kPaper, mc::Layout::kThreePerStation}) {
    const ModuleGeometry g = mc::MakeGeometry(layout);
    const Solver solver(g, SolverOptions{});
    const Observation clean = layout == mc::Layout::kPaper ? PaperHandFrame() : ThreeHandFrame();
    for (size_t spot = 0; spot < clean.spots.size(); ++spot) {
      for (int coord = 0; coord < 2; ++coord) {
        Observation obs = clean;
        obs.spots[spot].uv_m[coord] += 0.020;
        Vector6 est;
        const SolveSummary s = solver.Solve(obs, Start(), &est);
        const std::string what = std::string(mc::Name(layout)) + " spot " + std::to_string(spot) +
                                 " coord " + std::to_string(coord) + ": " + s.BriefReport();
        if (layout == mc::Layout::kPaper) {
          // 2+2 parallel lasers: a u error spreads over all four spots, a v error over the two
          // spots of its screen; the candidates are tied and the outlier cannot be located.
          EXPECT_EQ(s.status, SolveStatus::kUnresolvedOutlier) << what;
          EXPECT_FALSE(IsUsable(s.status)) << what;
          EXPECT_TRUE(s.rejected_spot_indices.empty()) << what;
          EXPECT_TRUE(est.allFinite());
        } else {
          // 3+3: located, removed, and the rest solved and tested.
          ASSERT_EQ(s.status, SolveStatus::kConverged) << what;
          ASSERT_EQ(s.rejected_spot_indices.size(), 1u) << what;
          EXPECT_EQ(s.rejected_spot_indices[0], static_cast<int>(spot)) << what;
          EXPECT_EQ(s.spots_used, 5);
          EXPECT_TRUE(s.tested);
          EXPECT_GT(s.redundancy, 0);
          EXPECT_LE(s.test_statistic, s.test_threshold) << what;
          EXPECT_LE(mc::DeterminedNees(est - HandPose(), s.covariance), Bound()) << what;
        }
      }
    }
  }
}

// The EKF, from a prior at the truth with a solve's covariance, takes the same hand frames: it
// leaves out exactly the bad spot (its prediction gives every spot redundancy) or does not update.
TEST(HandFrames, EkfLeavesOutTheBadSpotOrDoesNotUpdate) {
  for (mc::Layout layout : {mc::Layout::kPaper, mc::Layout::kThreePerStation}) {
    const ModuleGeometry g = mc::MakeGeometry(layout);
    const Observation clean = layout == mc::Layout::kPaper ? PaperHandFrame() : ThreeHandFrame();
    Matrix6 P0;
    ASSERT_TRUE(CovarianceAt(g, SolverOptions{}, clean, HandPose(), &P0, nullptr, nullptr));
    for (size_t spot = 0; spot < clean.spots.size(); ++spot) {
      for (int coord = 0; coord < 2; ++coord) {
        Observation obs = clean;
        obs.spots[spot].uv_m[coord] += 0.020;
        DisplacementEkf ekf(g, EkfOptions{});
        ekf.Initialize(HandPose(), P0, 0);
        const DisplacementEkf::UpdateSummary u = ekf.Update(obs, 0);
        const std::string what = std::string(mc::Name(layout)) + " spot " + std::to_string(spot) +
                                 " coord " + std::to_string(coord) + ": " + u.message;
        EXPECT_TRUE(u.tested);
        EXPECT_GT(u.test_statistic, u.test_threshold) << what;
        if (u.accepted) {
          EXPECT_EQ(u.status, DisplacementEkf::UpdateStatus::kUpdatedWithoutOutlier) << what;
          ASSERT_EQ(u.rejected_spot_indices.size(), 1u) << what;
          EXPECT_EQ(u.rejected_spot_indices[0], static_cast<int>(spot)) << what;
          EXPECT_LE(mc::DeterminedNees(ekf.state() - HandPose(), ekf.covariance()), Bound())
              << what;
        } else {
          EXPECT_EQ(u.status, DisplacementEkf::UpdateStatus::kUnresolvedOutlier) << what;
          EXPECT_EQ(ekf.state(), HandPose()) << what;
        }
      }
    }
  }
}

// A spot with no redundancy cannot be tested: one spot on screen A with both of screen B's
// determines theta and phi alone, so an error in it is absorbed by them and the test passes. The
// solve says so (untestable_spots), and the spots that have redundancy stay testable.
TEST(HandFrames, ASpotWithoutRedundancyIsReportedUntestable) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  const Solver solver(g, SolverOptions{});
  Observation obs = PaperHandFrame();
  obs.spots.erase(obs.spots.begin() + 1);  // screen A laser 1
  Vector6 est;
  SolveSummary s = solver.Solve(obs, Start(), &est);
  ASSERT_EQ(s.status, SolveStatus::kConverged) << s.BriefReport();
  EXPECT_TRUE(s.tested);
  EXPECT_EQ(s.redundancy, 1);  // the v difference of screen B's two spots
  EXPECT_EQ(s.untestable_spots, 1);
  obs.spots[0].uv_m.y() += 0.020;  // the untestable spot: absorbed by theta, not seen
  s = solver.Solve(obs, Start(), &est);
  EXPECT_EQ(s.status, SolveStatus::kConverged) << s.BriefReport();
  EXPECT_EQ(s.untestable_spots, 1);
  EXPECT_GT(std::abs(est[kTheta]), 1e-4);  // 20 mm over 100 m
  obs.spots[0].uv_m.y() -= 0.020;
  obs.spots[2].uv_m.y() += 0.020;  // a screen B spot: its v is tested, but tied with the other
  s = solver.Solve(obs, Start(), &est);
  EXPECT_EQ(s.status, SolveStatus::kUnresolvedOutlier) << s.BriefReport();
}

TEST(Ekf, RejectsTwoSpotsOfOneLaserOnOneScreen) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  DisplacementEkf ekf(g, EkfOptions{});
  Matrix6 P0;
  ASSERT_TRUE(
      CovarianceAt(g, SolverOptions{}, PaperHandFrame(), HandPose(), &P0, nullptr, nullptr));
  ekf.Initialize(HandPose(), P0, 0);
  Observation obs = PaperHandFrame();
  obs.spots[3] = obs.spots[2];  // laser 0 twice on screen B, laser 1 missing
  obs.spots[3].uv_m.y() += 1e-4;
  const DisplacementEkf::UpdateSummary u = ekf.Update(obs, 1000);
  EXPECT_EQ(u.status, DisplacementEkf::UpdateStatus::kInvalidInput);
  EXPECT_FALSE(u.accepted);
  EXPECT_NE(std::string(u.message).find("two spots"), std::string::npos) << u.message;
  EXPECT_EQ(ekf.state(), HandPose());
  EXPECT_EQ(ekf.utime(), 0);
}

// The seeded Monte-Carlo of docs/displacement.md on a few hundred frames. Measured with these
// seeds (see the figures in the comments); the bounds are a little looser.
TEST(OutlierMonteCarlo, SolverPaperLayout) {
  const mc::Counts clean = mc::RunSolver(mc::Layout::kPaper, false, 2000, 11);
  const mc::Counts bad = mc::RunSolver(mc::Layout::kPaper, true, 400, 12);
  std::printf("paper solver: clean flagged %d/%d; outlier usable %d, unresolved %d, bad %d\n",
              clean.flagged, clean.frames, bad.usable, bad.unresolved, bad.bad);
  EXPECT_LE(clean.flagged, 4);  // 2x the nominal 0.1% of 2000 frames (measured: 0)
  EXPECT_LE(clean.bad, 4);
  EXPECT_GE(bad.unresolved, 396);  // measured: 400 of 400 (never locatable with 2+2 lasers)
  EXPECT_LE(bad.bad, bad.usable / 100);
}

TEST(OutlierMonteCarlo, SolverThreeLasersPerStation) {
  const mc::Counts clean = mc::RunSolver(mc::Layout::kThreePerStation, false, 2000, 13);
  const mc::Counts bad = mc::RunSolver(mc::Layout::kThreePerStation, true, 400, 14);
  std::printf("3+3 solver: clean flagged %d/%d; outlier resolved %d, unresolved %d, bad %d/%d\n",
              clean.flagged, clean.frames, bad.resolved, bad.unresolved, bad.bad, bad.usable);
  EXPECT_LE(clean.flagged, 4);
  EXPECT_GE(bad.resolved, 392);  // measured: 400 of 400
  EXPECT_EQ(bad.wrong_spot, 0);
  EXPECT_EQ(bad.missed, 0);
  EXPECT_LE(bad.bad, bad.usable / 100 + 1);
}

TEST(OutlierMonteCarlo, EkfBothLayouts) {
  for (mc::Layout layout : {mc::Layout::kPaper, mc::Layout::kThreePerStation}) {
    const mc::Counts clean = mc::RunEkf(layout, false, 1000, 15);
    const mc::Counts bad = mc::RunEkf(layout, true, 400, 16);
    std::printf("%s EKF: clean flagged %d/%d; outlier resolved %d, unresolved %d, bad %d/%d\n",
                mc::Name(layout), clean.flagged, clean.frames, bad.resolved, bad.unresolved,
                bad.bad, bad.usable);
    EXPECT_LE(clean.flagged, 2);   // 2x the nominal 0.1% of 1000
    EXPECT_GE(bad.resolved, 392);  // measured: 400 of 400 in both layouts
    EXPECT_EQ(bad.missed, 0);
    EXPECT_LE(bad.bad, bad.usable / 100 + 1);
  }
}

// With Gaussian noise the test has its nominal size: 0.1% of clean frames flagged.
TEST(OutlierMonteCarlo, GaussianNoiseFalseAlarmRateIsNominal) {
  const mc::Counts c = mc::RunSolver(mc::Layout::kPaper, false, 20000, 17, mc::Noise::kGaussian);
  std::printf("paper solver, Gaussian noise: flagged %d/%d\n", c.flagged, c.frames);
  EXPECT_GE(c.flagged, 5);   // nominal 20; Poisson 99.9% band about [8, 36]
  EXPECT_LE(c.flagged, 40);  // 2x nominal
}

// Item 4: rcond on unscaled columns (metres beside radians) truncated z at rcond = 1e-4 and gave
// it a sigma below the prior's. On scaled columns nothing is truncated there.
TEST(Truncation, ValidRcondDoesNotTruncateZ) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  const Observation obs = PaperHandFrame();
  SolverOptions o;
  Vector6 est_default;
  const SolveSummary d = Solver(g, o).Solve(obs, Start(), &est_default);
  o.rcond = 1e-4;
  Vector6 est;
  const SolveSummary s = Solver(g, o).Solve(obs, Start(), &est);
  EXPECT_EQ(s.status, SolveStatus::kConverged) << s.BriefReport();
  EXPECT_EQ(s.rank, 6);
  EXPECT_LE(std::sqrt(s.covariance(kZ, kZ)), o.z_prior_sigma_m);
  EXPECT_NEAR(std::sqrt(s.covariance(kZ, kZ)), std::sqrt(d.covariance(kZ, kZ)), 1e-9);
  EXPECT_LT((est - est_default).cwiseAbs().maxCoeff(), 1e-9);
}

// A truncated direction's variance is never below its prior's, and the step agrees with the
// covariance on rank: it does not move the estimate along a truncated direction.
TEST(Truncation, TruncatedDirectionsKeepAtLeastThePriorAndGetNoStep) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  const Observation obs = PaperHandFrame();
  for (double rcond : {1e-9, 1e-6, 1e-4, 1e-2, 0.03, 0.1, 0.3, 0.5}) {
    SolverOptions o;
    o.rcond = rcond;
    Vector6 start = HandPose();
    start += (Vector6() << 1e-3, -1e-3, 0.0, 1e-5, -1e-5, 1e-4).finished();
    Vector6 est;
    const SolveSummary s = Solver(g, o).Solve(obs, start, &est);
    ASSERT_TRUE(s.covariance.allFinite());
    const double sigma_z = std::sqrt(s.covariance(kZ, kZ));
    std::printf("rcond %g: rank %d, sigma_z %.4g m\n", rcond, s.rank, sigma_z);
    if (s.rank == 6) {
      EXPECT_LE(sigma_z, o.z_prior_sigma_m) << rcond;
      continue;
    }
    EXPECT_GE(sigma_z, o.z_prior_sigma_m) << "rcond " << rcond << ": " << s.BriefReport();
    // The scaled Jacobian at the estimate, by the test's own hand: the truncated directions are
    // its right singular vectors beyond the rank; the step taken has no component along them.
    Eigen::Matrix<double, 9, 6> J = Eigen::Matrix<double, 9, 6>::Zero();
    for (int k = 0; k < 4; ++k) {
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 6> Jk;
      ASSERT_TRUE(PredictSpot(g, est, obs.spots[k].screen, obs.spots[k].laser, &uv, &Jk));
      J.block<2, 6>(2 * k, 0) = Jk / obs.spots[k].sigma_m;
    }
    J(8, kZ) = 1.0 / o.z_prior_sigma_m;
    Vector6 D;
    for (int i = 0; i < 6; ++i) D[i] = J.col(i).norm();
    const Eigen::JacobiSVD<Eigen::Matrix<double, 9, 6>> svd(J * D.cwiseInverse().asDiagonal(),
                                                            Eigen::ComputeFullV);
    const Vector6 moved = D.cwiseProduct(est - start);
    for (int i = s.rank; i < 6; ++i)
      EXPECT_LT(std::abs(svd.matrixV().col(i).dot(moved)), 1e-3 * moved.norm())
          << "rcond " << rcond << ", direction " << i;
  }
}

// Levenberg-Marquardt from theta = 1.2 rad with a low damping limit: every trial step fails
// before lambda reaches it. That is STUCK (not usable), never CONVERGED.
TEST(Truncation, LevenbergMarquardtAtItsDampingLimitIsStuck) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  SolverOptions o;
  o.method = SolverOptions::Method::kLevenbergMarquardt;
  o.lm_max_lambda = 0.1;
  o.max_iterations = 100;
  Vector6 start;
  start << 0, 0, 100, 1.2, 0, 0;
  Vector6 est;
  const SolveSummary s =
      Solver(g, o).Solve(PredictAll(g, testing::PaperTruth(), mc::NoiseSigma()), start, &est);
  EXPECT_EQ(s.status, SolveStatus::kStuck) << s.BriefReport();
  EXPECT_FALSE(IsUsable(s.status));
  EXPECT_STREQ(ToString(s.status), "STUCK");
  EXPECT_TRUE(est.allFinite());
  EXPECT_TRUE(s.covariance.allFinite());
  // With the default damping limit the same solve converges.
  o.lm_max_lambda = SolverOptions{}.lm_max_lambda;
  EXPECT_EQ(Solver(g, o)
                .Solve(PredictAll(g, testing::PaperTruth(), mc::NoiseSigma()), start, &est)
                .status,
            SolveStatus::kConverged);
}

}  // namespace
}  // namespace civnav::displacement
