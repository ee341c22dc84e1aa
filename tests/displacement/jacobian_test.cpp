// Analytic Jacobians of the spot and range models against central differences.
#include <gtest/gtest.h>

#include <random>

#include "civnav/displacement/kinematics.h"
#include "test_util.h"

namespace civnav::displacement {
namespace {

Eigen::Vector3d RandomDirection(std::mt19937* rng, double max_tilt, double z_sign) {
  std::uniform_real_distribution<double> t(-max_tilt, max_tilt);
  return Eigen::Vector3d(t(*rng), t(*rng), z_sign).normalized();
}

// A toed-in geometry with 3 lasers per station and a tilted, offset distance meter.
ModuleGeometry RandomGeometry(std::mt19937* rng) {
  std::uniform_real_distribution<double> o(-1.5, 1.5), oz(-0.2, 0.2);
  ModuleGeometry g;
  for (int i = 0; i < 3; ++i) {
    g.lasers_a.push_back(Laser{{o(*rng), o(*rng), oz(*rng)}, RandomDirection(rng, 0.01, 1)});
    g.lasers_b.push_back(Laser{{o(*rng), o(*rng), oz(*rng)}, RandomDirection(rng, 0.01, -1)});
  }
  g.distance_meter = DistanceMeter{{o(*rng), o(*rng), 0.0}, RandomDirection(rng, 0.01, 1)};
  return g;
}

Vector6 RandomPose(std::mt19937* rng) {
  std::uniform_real_distribution<double> t(-0.5, 0.5), z(80, 120), a(-0.05, 0.05);
  Vector6 P;
  P << t(*rng), t(*rng), z(*rng), a(*rng), a(*rng), a(*rng);
  return P;
}

// Step per parameter: relative to the parameter's natural scale (metres, radians).
double Step(int i) { return i < 3 ? 1e-5 : 1e-7; }

TEST(Jacobian, SpotsMatchCentralDifferences) {
  std::mt19937 rng(2024);
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const ModuleGeometry g = trial == 0 ? ModuleGeometry::Paper() : RandomGeometry(&rng);
    ASSERT_TRUE(g.IsValid(nullptr));
    const Vector6 P = trial == 0 ? testing::PaperTruth() : RandomPose(&rng);
    for (Screen screen : {Screen::kA, Screen::kB}) {
      const int n = static_cast<int>(screen == Screen::kA ? g.lasers_b.size() : g.lasers_a.size());
      for (int l = 0; l < n; ++l) {
        Eigen::Vector2d uv;
        Eigen::Matrix<double, 2, 6> J;
        ASSERT_TRUE(PredictSpot(g, P, screen, l, &uv, &J));
        Eigen::Matrix<double, 2, 6> Jn;
        for (int i = 0; i < 6; ++i) {
          Vector6 Pp = P, Pm = P;
          Pp[i] += Step(i);
          Pm[i] -= Step(i);
          Eigen::Vector2d up, um;
          ASSERT_TRUE(PredictSpot(g, Pp, screen, l, &up, nullptr));
          ASSERT_TRUE(PredictSpot(g, Pm, screen, l, &um, nullptr));
          Jn.col(i) = (up - um) / (2 * Step(i));
        }
        for (int i = 0; i < 6; ++i) {
          // Relative to the column's scale (angles move spots by ~z per radian).
          const double scale = std::max(1.0, Jn.col(i).cwiseAbs().maxCoeff());
          EXPECT_LT((J.col(i) - Jn.col(i)).cwiseAbs().maxCoeff() / scale, 1e-6)
              << "trial " << trial << " screen " << static_cast<int>(screen) << " laser " << l
              << " param " << i << "\n"
              << J << "\n"
              << Jn;
        }
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 4 + 199 * 6);
}

TEST(Jacobian, RangeMatchesCentralDifferences) {
  std::mt19937 rng(99);
  for (int trial = 0; trial < 200; ++trial) {
    const ModuleGeometry g = RandomGeometry(&rng);
    const Vector6 P = RandomPose(&rng);
    double range = 0;
    Eigen::Matrix<double, 1, 6> J;
    ASSERT_TRUE(PredictRange(g, P, &range, &J));
    for (int i = 0; i < 6; ++i) {
      Vector6 Pp = P, Pm = P;
      Pp[i] += Step(i);
      Pm[i] -= Step(i);
      double rp = 0, rm = 0;
      ASSERT_TRUE(PredictRange(g, Pp, &rp, nullptr));
      ASSERT_TRUE(PredictRange(g, Pm, &rm, nullptr));
      const double numeric = (rp - rm) / (2 * Step(i));
      EXPECT_LT(std::abs(J(i) - numeric) / std::max(1.0, std::abs(numeric)), 1e-6)
          << "trial " << trial << " param " << i;
    }
  }
}

TEST(Jacobian, MatchesBeamGeometryAtZeroPose) {
  // At P = (0, 0, z, 0, 0, 0): a B spot moves by -1 per x, and by 0 per theta (second order);
  // an A spot moves by +1 per x and by z per theta in v.
  const ModuleGeometry g = ModuleGeometry::Paper();
  Vector6 P = Vector6::Zero();
  P[kZ] = 100;
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 6> J;
  ASSERT_TRUE(PredictSpot(g, P, Screen::kB, 0, &uv, &J));
  EXPECT_NEAR(J(0, kX), -1.0, 1e-12);
  EXPECT_NEAR(J(1, kY), -1.0, 1e-12);
  EXPECT_NEAR(J(0, kTheta), 0.0, 1e-12);
  EXPECT_NEAR(J(1, kTheta), 0.0, 1e-12);
  EXPECT_NEAR(J(0, kPsi), 1.0, 1e-12);  // u = -x + psi (o_y - y)
  EXPECT_NEAR(J.col(kZ).norm(), 0.0, 1e-12);
  ASSERT_TRUE(PredictSpot(g, P, Screen::kA, 0, &uv, &J));
  EXPECT_NEAR(J(0, kX), 1.0, 1e-12);
  EXPECT_NEAR(J(1, kTheta), 100.0, 1e-9);
  EXPECT_NEAR(J(0, kPhi), -100.0, 1e-9);
  EXPECT_NEAR(J(0, kPsi), -1.0, 1e-12);  // u = x - psi o_y - z phi
}

}  // namespace
}  // namespace civnav::displacement
