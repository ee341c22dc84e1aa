#include "civnav/structured_light/laser.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

namespace civnav::structured_light {
namespace {

TEST(ParsePlane, AcceptsSignsExponentsAndSpaces) {
  Eigen::Vector4d p;
  std::string e;
  ASSERT_TRUE(ParsePlane("0.003,1,-0.018,-2.65e-02", &p, &e)) << e;
  EXPECT_EQ(p, Eigen::Vector4d(0.003, 1, -0.018, -2.65e-02));
  ASSERT_TRUE(ParsePlane(" 1 , +2E1,-3 ,4e-3 ", &p, &e)) << e;
  EXPECT_EQ(p, Eigen::Vector4d(1, 20, -3, 0.004));
}

TEST(ParsePlane, RejectsAnythingElse) {
  Eigen::Vector4d p(9, 9, 9, 9);
  std::string e;
  for (const char* bad : {"1,2,3", "1,2,3,4,5", "1,,3,4", "1,2,3,x", "1,2,3,nan", "1,2,3,inf",
                          "1,2,3,1e999", "1,2,3,4 5", "1;2;3;4", "", "1,2,3,4m"}) {
    EXPECT_FALSE(ParsePlane(bad, &p, &e)) << bad;
    EXPECT_NE(e.find("expected A,B,C,D"), std::string::npos) << e;
  }
  EXPECT_EQ(p, Eigen::Vector4d(9, 9, 9, 9));  // untouched
  ParsePlane("1,2,3,x", &p, &e);
  EXPECT_NE(e.find("D = \"x\" is not a number"), std::string::npos) << e;
  ParsePlane("1,2", &p, &e);
  EXPECT_NE(e.find("has 2 values"), std::string::npos) << e;
}

TEST(LaserPlane, ImpossibleGeometryIsRefused) {
  std::string e;
  EXPECT_FALSE(LaserPlane::Create({0, 1, 0.3, 0}, &e));
  EXPECT_NE(e.find("through the camera centre"), std::string::npos) << e;
  EXPECT_FALSE(LaserPlane::Create({2, 0, 0, 0.5}, &e));
  EXPECT_NE(e.find("camera x axis as its normal"), std::string::npos) << e;
  EXPECT_FALSE(LaserPlane::Create({0, 0, 0, 0.5}, &e));
  EXPECT_FALSE(LaserPlane::Create({0, NAN, 0, 0.5}, &e));
  EXPECT_THROW(LaserPlane(Eigen::Vector4d(0, 1, 0, 0)), std::invalid_argument);
  EXPECT_TRUE(LaserPlane::Create({0.003, 1, -0.018, -2.65e-02}, &e)) << e;
}

TEST(LaserPlane, ProfileFrameIsTheFootAndTheProjectedXAxis) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0, 1);
  for (int i = 0; i < 200; ++i) {
    Eigen::Vector4d abcd(g(rng), g(rng), g(rng), g(rng));
    std::string e;
    const auto p = LaserPlane::Create(abcd, &e);
    ASSERT_TRUE(p) << e;
    const Eigen::Matrix3d& R = p->rotation();
    EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(R.determinant(), 1, 1e-12);
    const Eigen::Vector3d xp = R.row(0), yp = R.row(1), zp = R.row(2);
    // The origin is on the plane and is the point of it nearest the camera centre.
    EXPECT_NEAR(abcd.head<3>().dot(p->origin()) + abcd[3], 0, 1e-12 * (1 + abcd.norm()));
    EXPECT_LT(p->origin().cross(abcd.head<3>()).norm(), 1e-12 * (1 + abcd.norm()));
    // x_p is e_x projected into the plane; z_p lies in it, points away from the camera.
    EXPECT_NEAR(xp.dot(p->normal()), 0, 1e-12);
    EXPECT_NEAR(zp.dot(p->normal()), 0, 1e-12);
    EXPECT_LT(xp.cross(Eigen::Vector3d::UnitX() - p->normal().x() * p->normal()).norm(), 1e-12);
    EXPECT_GT(xp.x(), 0);
    EXPECT_GE(zp.z(), 0);
    EXPECT_LT(std::abs(std::abs(yp.dot(p->normal())) - 1), 1e-12);
    // Camera centre -> (0, signed distance, 0); a plane point -> y_p = 0; round trip.
    const Eigen::Vector3d c = p->ToProfile(Eigen::Vector3d::Zero());
    EXPECT_NEAR(c.x(), 0, 1e-12);
    EXPECT_NEAR(c.z(), 0, 1e-12);
    EXPECT_NEAR(std::abs(c.y()), std::abs(p->offset()), 1e-12);
    const Eigen::Vector3d on = p->ToCamera({g(rng), 0, g(rng)});
    EXPECT_NEAR(p->normal().dot(on) + p->offset(), 0, 1e-12);
    // Scaling or negating (A, B, C, D) changes nothing.
    const LaserPlane q(-3.5 * abcd);
    EXPECT_LT((q.rotation() - R).norm(), 1e-12);
    EXPECT_LT((q.origin() - p->origin()).norm(), 1e-12);
  }
}

TEST(LaserPlane, PaperFormAndGeneralFormGiveTheSameProfile) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ua(-1.2, 1.2), up(0.02, 0.5), uq(-0.6, 0.6);
  for (int i = 0; i < 100; ++i) {
    const double alpha = ua(rng), py = up(rng) * (i % 2 ? 1 : -1);
    // The general form written out by hand, not through LaserPlane::Paper.
    const LaserPlane general(Eigen::Vector4d(0, std::cos(alpha), -std::sin(alpha), py) * 2.0);
    // Its frame is the paper's: X_p = Rx(alpha) X_c + (0, P_Y, 0).
    const Eigen::Matrix3d Rx =
        Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX()).toRotationMatrix();
    EXPECT_LT((general.rotation() - Rx).norm(), 1e-12);
    const Eigen::Vector3d X(uq(rng), uq(rng), 1 + up(rng));
    EXPECT_LT((general.ToProfile(X) - (Rx * X + Eigen::Vector3d(0, py, 0))).norm(), 1e-12);
    for (int j = 0; j < 20; ++j) {
      const Eigen::Vector2d ray(uq(rng), uq(rng));
      const auto paper = PaperProfilePoint(alpha, py, ray);
      RayStatus st;
      const auto Xc = general.Intersect(ray, &st);
      ASSERT_EQ(paper.has_value(), Xc.has_value()) << ToString(st);
      if (!Xc) continue;
      const Eigen::Vector3d Xp = general.ToProfile(*Xc);
      EXPECT_NEAR(Xp.y(), 0, 1e-9);
      EXPECT_NEAR(Xp.x(), paper->x(), 1e-9 * (1 + std::abs(Xp.x())));
      EXPECT_NEAR(Xp.z(), paper->y(), 1e-9 * (1 + std::abs(Xp.z())));
    }
  }
}

TEST(LaserPlane, PaperSignsOnAnExample) {
  // alpha = 30 deg, P_Y = 0.1 m: the stripe crosses the optical axis at z_c = P_Y/sin(a) = 0.2 m.
  const double a = M_PI / 6;
  const auto p = PaperProfilePoint(a, 0.1, {0, 0});
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->y(), 0.2 * std::cos(a), 1e-12);  // z_p = z_c cos(a)
  const auto X = LaserPlane::Paper(a, 0.1).Intersect({0, 0});
  ASSERT_TRUE(X);
  EXPECT_NEAR(X->z(), 0.2, 1e-12);
  // A ray looking up (y < 0) steeply enough meets the plane behind the camera.
  RayStatus st;
  EXPECT_FALSE(LaserPlane::Paper(a, 0.1).Intersect({0, std::tan(a) + 0.1}, &st));
  EXPECT_FALSE(PaperProfilePoint(a, 0.1, {0, std::tan(a) + 0.1}));
}

TEST(LaserPlane, RaysParallelOrBehindGiveNoPoint) {
  const LaserPlane plane(Eigen::Vector4d(0, 1, 0, -0.2));  // y = 0.2 m (below the camera)
  RayStatus st = RayStatus::kOk;
  EXPECT_FALSE(plane.Intersect({0.3, 0.0}, &st));
  EXPECT_EQ(st, RayStatus::kParallel);
  EXPECT_FALSE(plane.Intersect({0.3, -0.1}, &st));
  EXPECT_EQ(st, RayStatus::kBehind);
  const auto X = plane.Intersect({0.1, 0.1}, &st);
  ASSERT_TRUE(X);
  EXPECT_EQ(st, RayStatus::kOk);
  EXPECT_LT((*X - Eigen::Vector3d(0.2, 0.2, 2.0)).norm(), 1e-12);
}

TEST(LaserPlane, IntersectionDerivativeMatchesFiniteDifference) {
  const LaserPlane plane(Eigen::Vector4d(0.003, 1, -0.018, -2.65e-02));
  const Eigen::Vector2d q(0.12, 0.2);
  Eigen::Matrix<double, 3, 2> J;
  ASSERT_TRUE(plane.Intersect(q, nullptr, &J));
  const double h = 1e-6;
  for (int c = 0; c < 2; ++c) {
    Eigen::Vector2d d = Eigen::Vector2d::Zero();
    d[c] = h;
    const Eigen::Vector3d fd = (*plane.Intersect(q + d) - *plane.Intersect(q - d)) / (2 * h);
    EXPECT_LT((fd - J.col(c)).norm(), 1e-6 * (1 + J.col(c).norm()));
  }
}

}  // namespace
}  // namespace civnav::structured_light
