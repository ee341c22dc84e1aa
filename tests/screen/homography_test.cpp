#include <gtest/gtest.h>

#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "civnav/screen/screen.h"

namespace civnav::screen {
namespace {

using Corners = std::array<Eigen::Vector2d, 4>;

// A 0.6 m x 0.4 m screen seen in perspective (and mirrored, the camera is behind it).
const Corners kPx = {Eigen::Vector2d(581.3, 52.7), Eigen::Vector2d(64.2, 71.9),
                     Eigen::Vector2d(88.5, 431.0), Eigen::Vector2d(560.8, 402.4)};
const Corners kM = {Eigen::Vector2d(-0.3, -0.2), Eigen::Vector2d(0.3, -0.2),
                    Eigen::Vector2d(0.3, 0.2), Eigen::Vector2d(-0.3, 0.2)};

// Expects FromCorners to throw with a message containing `needle`.
void ExpectThrowsWith(const Corners& px, const Corners& m, const std::string& needle) {
  try {
    Homography::FromCorners(px, m);
    ADD_FAILURE() << "no exception; expected one mentioning '" << needle << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Homography, ExactOnTheFourCorners) {
  const Homography h = Homography::FromCorners(kPx, kM);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT((h.PixelToScreen(kPx[i]) - kM[i]).norm(), 1e-9) << i;
    EXPECT_LT((h.ScreenToPixel(kM[i]) - kPx[i]).norm(), 1e-9) << i;
  }
}

TEST(Homography, WIsOneAtTheCornerCentroidAndPositiveOnTheScreen) {
  const Homography h = Homography::FromCorners(kPx, kM);
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : kPx) c += p / 4.0;
  EXPECT_NEAR(h.H().row(2).dot(c.homogeneous()), 1.0, 1e-12);
  for (const auto& p : kPx) EXPECT_GT(h.H().row(2).dot(p.homogeneous()), 0.0);
}

TEST(Homography, RoundTripPixelToScreenToPixel) {
  const Homography h = Homography::FromCorners(kPx, kM);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> x(0.0, 639.0), y(0.0, 479.0);
  for (int k = 0; k < 100; ++k) {
    const Eigen::Vector2d px(x(rng), y(rng));
    EXPECT_LT((h.ScreenToPixel(h.PixelToScreen(px)) - px).norm(), 1e-9) << px.transpose();
  }
}

TEST(Homography, RecoversAKnownProjectiveMap) {
  Eigen::Matrix3d truth;  // px -> m, with real perspective terms
  truth << 1.1e-3, 2.0e-4, -0.31, -1.5e-4, 1.3e-3, -0.22, 2.0e-4, -3.0e-4, 1.0;
  const Eigen::Matrix3d inv = truth.inverse();
  Corners px;
  for (int i = 0; i < 4; ++i) px[i] = (inv * kM[i].homogeneous()).hnormalized();
  const Homography h = Homography::FromCorners(px, kM);
  // Same matrix up to scale...
  const Eigen::Matrix3d a = h.H() / h.H().norm(), b = truth / truth.norm();
  EXPECT_LT(std::min((a - b).norm(), (a + b).norm()), 1e-10);
  // ...so the same map away from the corners too.
  for (const Eigen::Vector2d& p :
       {Eigen::Vector2d(10, 20), Eigen::Vector2d(320, 240), Eigen::Vector2d(600, 470)}) {
    const Eigen::Vector2d expected = (truth * p.homogeneous()).hnormalized();
    EXPECT_LT((h.PixelToScreen(p) - expected).norm(), 1e-12) << p.transpose();
  }
}

TEST(Homography, DegenerateCornersThrowSayingWhy) {
  Corners px = kPx;
  px[2] = px[1];
  ExpectThrowsWith(px, kM, "corners_px[1] and corners_px[2] coincide");

  Corners m = kM;
  m[3] = Eigen::Vector2d(0.0, -0.2);  // on the line through corners 0 and 1
  ExpectThrowsWith(kPx, m, "corners_m[0], [1] and [3] are collinear");

  px = kPx;
  px[0].x() = std::numeric_limits<double>::quiet_NaN();
  ExpectThrowsWith(px, kM, "corners_px[0] is not finite");

  m = kM;
  m[2].y() = std::numeric_limits<double>::infinity();
  ExpectThrowsWith(kPx, m, "corners_m[2] is not finite");

  px = kPx;
  std::swap(px[0], px[1]);  // a bow tie: orderings disagree
  ExpectThrowsWith(px, kM, "ordered inconsistently");

  const Corners all_same = {Eigen::Vector2d(1, 1), Eigen::Vector2d(1, 1), Eigen::Vector2d(1, 1),
                            Eigen::Vector2d(1, 1)};
  ExpectThrowsWith(all_same, kM, "coincide");
}

TEST(Homography, JacobianMatchesCentralDifferences) {
  const Homography h = Homography::FromCorners(kPx, kM);
  const double step = 1e-3;  // pixels
  for (const Eigen::Vector2d& px :
       {Eigen::Vector2d(100.5, 80.25), Eigen::Vector2d(320, 240), Eigen::Vector2d(550.3, 410.9)}) {
    Eigen::Matrix2d numeric;
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector2d d = step * Eigen::Vector2d::Unit(k);
      numeric.col(k) = (h.PixelToScreen(px + d) - h.PixelToScreen(px - d)) / (2 * step);
    }
    const Eigen::Matrix2d J = h.JacobianAt(px);
    EXPECT_LT((J - numeric).norm(), 1e-9 * J.norm()) << px.transpose() << "\n" << J;
    EXPECT_GT(J.norm(), 1e-4);  // ~1 mm per pixel: not trivially zero
  }
}

TEST(Homography, FromMatrixAndIdentity) {
  const Homography id;
  EXPECT_LT((id.PixelToScreen(Eigen::Vector2d(3, 4)) - Eigen::Vector2d(3, 4)).norm(), 1e-15);
  const Homography h = Homography::FromCorners(kPx, kM);
  const Homography g = Homography::FromMatrix(5.0 * h.H());
  EXPECT_LT(
      (g.PixelToScreen(Eigen::Vector2d(200, 300)) - h.PixelToScreen(Eigen::Vector2d(200, 300)))
          .norm(),
      1e-12);
  EXPECT_THROW(Homography::FromMatrix(Eigen::Matrix3d::Zero()), std::invalid_argument);
  Eigen::Matrix3d rank2 = Eigen::Matrix3d::Identity();
  rank2(2, 2) = 0.0;
  EXPECT_THROW(Homography::FromMatrix(rank2), std::invalid_argument);
}

}  // namespace
}  // namespace civnav::screen
