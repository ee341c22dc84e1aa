#include <gtest/gtest.h>

#include <random>

#include "civnav/displacement/kinematics.h"
#include "test_util.h"

namespace civnav::displacement {
namespace {

using testing::PaperTruth;

TEST(Kinematics, PaperSanityNumbersOnScreenB) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  Eigen::Vector2d uv0, uv1;
  ASSERT_TRUE(PredictSpot(g, PaperTruth(), Screen::kB, 0, &uv0, nullptr));
  ASSERT_TRUE(PredictSpot(g, PaperTruth(), Screen::kB, 1, &uv1, nullptr));
  EXPECT_NEAR(uv0.x(), -0.100, 1e-3);
  EXPECT_NEAR(uv0.y(), -0.020, 1e-3);
  EXPECT_NEAR(uv1.x(), -0.100, 1e-3);
  EXPECT_NEAR(uv1.y(), -0.120, 1e-3);
}

// The paper's printed equation 5 ("B rows") gives (0.106, -2.020, 0.106, -1.920) for these spots;
// our derivation from B_T_A = A_T_B^-1 does not, and a direct geometric construction agrees with
// ours.
TEST(Kinematics, PaperEquation5BRowsAreNotReproduced) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  const Vector6 P = PaperTruth();
  const Eigen::Vector4d paper(0.106, -2.020, 0.106, -1.920);
  Eigen::Vector4d ours;
  Eigen::Vector2d uv;
  ASSERT_TRUE(PredictSpot(g, P, Screen::kB, 0, &uv, nullptr));
  ours.head<2>() = uv;
  ASSERT_TRUE(PredictSpot(g, P, Screen::kB, 1, &uv, nullptr));
  ours.tail<2>() = uv;
  EXPECT_GT((ours - paper).cwiseAbs().maxCoeff(), 0.1);
  // Independent construction: intersect the beam with the plane of screen B in A's frame.
  const Eigen::Isometry3d A_T_B = toTransform(P);
  const Eigen::Vector3d n = A_T_B.linear().col(2);
  for (int i = 0; i < 2; ++i) {
    const Laser& l = g.lasers_a[i];
    const double s = n.dot(A_T_B.translation() - l.origin_m) / n.dot(l.direction);
    const Eigen::Vector3d p_B = A_T_B.inverse() * (l.origin_m + s * l.direction);
    EXPECT_NEAR(p_B.z(), 0.0, 1e-9);
    EXPECT_NEAR(p_B.x(), ours[2 * i], 1e-12);
    EXPECT_NEAR(p_B.y(), ours[2 * i + 1], 1e-12);
  }
}

TEST(Kinematics, ScreenASpotsMatchGeometricConstruction) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  const Vector6 P = PaperTruth();
  const Eigen::Isometry3d A_T_B = toTransform(P);
  for (int j = 0; j < 2; ++j) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(PredictSpot(g, P, Screen::kA, j, &uv, nullptr));
    const Eigen::Vector3d o = A_T_B * g.lasers_b[j].origin_m;
    const Eigen::Vector3d d = A_T_B.linear() * g.lasers_b[j].direction;
    const Eigen::Vector3d p = o - o.z() / d.z() * d;
    EXPECT_NEAR(uv.x(), p.x(), 1e-12);
    EXPECT_NEAR(uv.y(), p.y(), 1e-12);
  }
  // B's beams hit A about where the tilt of B puts them: x - z phi, y + z theta.
  Eigen::Vector2d uv;
  ASSERT_TRUE(PredictSpot(g, P, Screen::kA, 0, &uv, nullptr));
  EXPECT_NEAR(uv.x(), 0.1 - 100 * 0.002 - 1.0 * 0.003, 2e-3);
  EXPECT_NEAR(uv.y(), 1.02 + 1.0 + 100 * 0.001, 2e-3);
}

TEST(Kinematics, TransformRoundTrip) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> t(-200, 200), a(-1.5, 1.5), psi(-3.1, 3.1);
  for (int i = 0; i < 1000; ++i) {
    Vector6 p;
    p << t(rng), t(rng), t(rng), a(rng), a(rng), psi(rng);
    const Vector6 q = fromTransform(toTransform(p));
    EXPECT_LT((p - q).cwiseAbs().maxCoeff(), 1e-9) << p.transpose() << " vs " << q.transpose();
  }
}

// R = Rx(theta) Ry(phi) Rz(psi), checked against matrices worked out by hand (not recomputed the
// way the code does it): at right angles each entry is 0 or +-1.
TEST(Kinematics, TransformIsTxyzRxRyRz) {
  Vector6 p;
  p << 1, 2, 3, M_PI / 2, 0, M_PI / 2;
  Eigen::Isometry3d T = toTransform(p);
  // Rx(90) Rz(90): Rz takes x to y, Rx takes y to z, so R e_x = e_z; R e_y = -e_x; R e_z = -e_y.
  Eigen::Matrix3d R;
  R << 0, -1, 0,  //
      0, 0, -1,   //
      1, 0, 0;
  EXPECT_LT((T.linear() - R).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(T.translation(), Eigen::Vector3d(1, 2, 3));
  // p_A = R p_B + t: B's x axis tip (1, 0, 0) lands at t + e_z in A.
  EXPECT_LT((T * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(1, 2, 4)).norm(), 1e-15);
  // Ry(90) alone: x to -z, z to x.
  p << 0, 0, 0, 0, M_PI / 2, 0;
  R << 0, 0, 1,  //
      0, 1, 0,   //
      -1, 0, 0;
  EXPECT_LT((toTransform(p).linear() - R).cwiseAbs().maxCoeff(), 1e-15);
  // Rx(90) Ry(90): Ry takes z to x (Rx keeps it), x to -z then Rx takes -z to y, y to z.
  p << 0, 0, 0, M_PI / 2, M_PI / 2, 0;
  R << 0, 0, 1,  //
      1, 0, 0,   //
      0, 1, 0;
  EXPECT_LT((toTransform(p).linear() - R).cwiseAbs().maxCoeff(), 1e-15);
  // The other order, Ry(90) Rx(90), would take e_x to Ry e_x = -e_z, not to e_y.
  EXPECT_GT((toTransform(p).linear().col(0) - Eigen::Vector3d(0, 0, -1)).norm(), 1.0);
}

// Spots and Jacobian at a pose worked out by hand. At P0 = (x, y, z, 0, 0, 0) with the paper's
// beams (along z), a B laser at (0, Y) hits screen A at (x, y + Y) and an A laser at (0, Y) hits
// screen B at (-x, Y - y). To first order in the angles (small-angle R = I + [w]x):
//   screen A: u = x - Y psi - z phi,  v = y + Y + z theta;
//   screen B: u = -x + (Y - y) psi,   v = Y - y + x psi;
// so d(u, v)/dP on screen A = [1 0 0 0 -z -Y; 0 1 0 z 0 0], on screen B = [-1 0 0 0 0 Y-y;
// 0 -1 0 0 0 x]; no spot depends on z at zero angles.
TEST(Kinematics, SpotsAndJacobianAtAPoseWorkedOutByHand) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  const double x = 0.1, y = 0.2, z = 100;
  const Vector6 P = (Vector6() << x, y, z, 0, 0, 0).finished();
  const double Ys[2] = {1.0, 0.9};
  for (int l = 0; l < 2; ++l) {
    const double Y = Ys[l];
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 6> J;
    ASSERT_TRUE(PredictSpot(g, P, Screen::kA, l, &uv, &J));
    EXPECT_LT((uv - Eigen::Vector2d(x, y + Y)).norm(), 1e-12) << l;
    Eigen::Matrix<double, 2, 6> hand;
    hand << 1, 0, 0, 0, -z, -Y,  //
        0, 1, 0, z, 0, 0;
    EXPECT_LT((J - hand).cwiseAbs().maxCoeff(), 1e-9) << "screen A, laser " << l << "\n" << J;
    ASSERT_TRUE(PredictSpot(g, P, Screen::kB, l, &uv, &J));
    EXPECT_LT((uv - Eigen::Vector2d(-x, Y - y)).norm(), 1e-12) << l;
    hand << -1, 0, 0, 0, 0, Y - y,  //
        0, -1, 0, 0, 0, x;
    EXPECT_LT((J - hand).cwiseAbs().maxCoeff(), 1e-9) << "screen B, laser " << l << "\n" << J;
  }
  // A quarter turn in psi at (0, 0, 100): B's laser (0, 1) is carried to (-1, 0) on screen A;
  // A's laser (0, 1) is seen from B, turned back, at (1, 0).
  const Vector6 Q = (Vector6() << 0, 0, 100, 0, 0, M_PI / 2).finished();
  Eigen::Vector2d uv;
  ASSERT_TRUE(PredictSpot(g, Q, Screen::kA, 0, &uv, nullptr));
  EXPECT_LT((uv - Eigen::Vector2d(-1, 0)).norm(), 1e-12);
  ASSERT_TRUE(PredictSpot(g, Q, Screen::kB, 0, &uv, nullptr));
  EXPECT_LT((uv - Eigen::Vector2d(1, 0)).norm(), 1e-12);
}

TEST(Kinematics, ScreenBSpotsDoNotDependOnZForParallelBeams) {
  const ModuleGeometry g = ModuleGeometry::Paper();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> dz(-20, 20);
  for (int i = 0; i < 100; ++i) {
    Vector6 P = PaperTruth();
    Vector6 Q = P;
    Q[kZ] += dz(rng);
    for (int l = 0; l < 2; ++l) {
      Eigen::Vector2d a, b;
      ASSERT_TRUE(PredictSpot(g, P, Screen::kB, l, &a, nullptr));
      ASSERT_TRUE(PredictSpot(g, Q, Screen::kB, l, &b, nullptr));
      EXPECT_NEAR((a - b).norm(), 0.0, 1e-12);
    }
    // ... while screen A's spots do move with z when B is tilted.
    Eigen::Vector2d a, b;
    ASSERT_TRUE(PredictSpot(g, P, Screen::kA, 0, &a, nullptr));
    ASSERT_TRUE(PredictSpot(g, Q, Screen::kA, 0, &b, nullptr));
    EXPECT_GT((a - b).norm(), 1e-3 * std::abs(Q[kZ] - P[kZ]) * 0.5);
  }
}

TEST(Kinematics, MissingBeamsReportFalse) {
  ModuleGeometry g = ModuleGeometry::Paper();
  Vector6 P = PaperTruth();
  P[kTheta] = M_PI / 2;  // screen B edge-on to A's beams
  Eigen::Vector2d uv(7, 7);
  EXPECT_FALSE(PredictSpot(g, P, Screen::kB, 0, &uv, nullptr));
  EXPECT_EQ(uv, Eigen::Vector2d(7, 7));
  P = PaperTruth();
  P[kZ] = -100;  // screen B behind A's lasers
  EXPECT_FALSE(PredictSpot(g, P, Screen::kB, 0, &uv, nullptr));
  EXPECT_FALSE(PredictSpot(g, PaperTruth(), Screen::kB, 2, &uv, nullptr));
  double range = 0;
  EXPECT_FALSE(PredictRange(g, PaperTruth(), &range, nullptr));
}

TEST(Kinematics, DistanceMeterMeasuresZAtNominalAttitude) {
  ModuleGeometry g = ModuleGeometry::Paper();
  g.distance_meter = DistanceMeter{};
  Vector6 P = Vector6::Zero();
  P << 0.3, -0.2, 97.5, 0, 0, 0.01;
  double range = 0;
  ASSERT_TRUE(PredictRange(g, P, &range, nullptr));
  EXPECT_NEAR(range, 97.5, 1e-12);
  ASSERT_TRUE(PredictRange(g, PaperTruth(), &range, nullptr));
  EXPECT_NEAR(range, 100.0, 0.01);
}

TEST(Kinematics, PredictAllListsScreenAThenScreenB) {
  ModuleGeometry g = ModuleGeometry::Paper();
  g.distance_meter = DistanceMeter{};
  const Observation obs = PredictAll(g, PaperTruth(), 0.002);
  ASSERT_EQ(obs.spots.size(), 4u);
  EXPECT_EQ(obs.spots[0].screen, Screen::kA);
  EXPECT_EQ(obs.spots[1].screen, Screen::kA);
  EXPECT_EQ(obs.spots[1].laser, 1);
  EXPECT_EQ(obs.spots[2].screen, Screen::kB);
  EXPECT_EQ(obs.spots[3].sigma_m, 0.002);
  ASSERT_TRUE(obs.range_m.has_value());
  EXPECT_EQ(obs.range_sigma_m, 0.002);
}

TEST(ModuleGeometry, ValidationNamesTheField) {
  std::string error;
  EXPECT_TRUE(ModuleGeometry::Paper().IsValid(&error)) << error;
  ModuleGeometry g = ModuleGeometry::Paper();
  g.lasers_a[1].direction = Eigen::Vector3d(0, 0, 2);
  EXPECT_FALSE(g.IsValid(&error));
  EXPECT_NE(error.find("lasers_a[1].direction"), std::string::npos) << error;
  g = ModuleGeometry::Paper();
  g.lasers_b[0].direction = Eigen::Vector3d::Zero();
  EXPECT_FALSE(g.IsValid(&error));
  EXPECT_NE(error.find("lasers_b[0].direction"), std::string::npos) << error;
  g = ModuleGeometry::Paper();
  g.lasers_b[1].direction = Eigen::Vector3d(1, 0, 0);  // parallel to screen A
  EXPECT_FALSE(g.IsValid(&error));
  EXPECT_NE(error.find("lasers_b[1]"), std::string::npos) << error;
  g = ModuleGeometry::Paper();
  g.lasers_a[0].direction = Eigen::Vector3d(0, 0, -1);  // away from screen B
  EXPECT_FALSE(g.IsValid(&error));
  g = ModuleGeometry::Paper();
  g.lasers_a.resize(9);
  EXPECT_FALSE(g.IsValid(&error));
  EXPECT_NE(error.find("lasers_a"), std::string::npos) << error;
  g = ModuleGeometry::Paper();
  g.nominal_distance_m = 0;
  EXPECT_FALSE(g.IsValid(&error));
  EXPECT_NE(error.find("nominal_distance_m"), std::string::npos) << error;
  g = ModuleGeometry::Paper();
  g.distance_meter = DistanceMeter{{0, 0, 0}, {0, 0, 0.5}};
  EXPECT_FALSE(g.IsValid(&error));
  EXPECT_NE(error.find("distance_meter"), std::string::npos) << error;
  g = ModuleGeometry::Paper();
  g.lasers_a[0].origin_m.x() = NAN;
  EXPECT_FALSE(g.IsValid(&error));
  EXPECT_NE(error.find("lasers_a[0].origin_m"), std::string::npos) << error;
}

}  // namespace
}  // namespace civnav::displacement
