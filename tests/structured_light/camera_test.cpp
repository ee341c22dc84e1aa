#include "civnav/structured_light/camera.h"

#include <gtest/gtest.h>

#include "test_util.h"

#include <cmath>
#include <random>

namespace civnav::structured_light {
namespace {

CameraIntrinsics Typical() { return testing::DistortedCamera(); }

TEST(Camera, InvalidIntrinsicsAreRefused) {
  CameraIntrinsics k = Typical();
  k.fx = 0;
  std::string e;
  EXPECT_FALSE(k.IsValid(&e));
  EXPECT_NE(e.find("fx"), std::string::npos) << e;
  EXPECT_THROW(Camera{k}, std::invalid_argument);
  k = Typical();
  k.k2 = std::nan("");
  EXPECT_FALSE(k.IsValid(&e));
  k = Typical();
  k.width = 0;
  EXPECT_FALSE(k.IsValid(&e));
}

TEST(Camera, PixelCentresAndNoDistortion) {
  CameraIntrinsics k;
  k.fx = 500;
  k.fy = 500;
  k.cx = 320;
  k.cy = 240;
  const Camera cam(k);
  EXPECT_TRUE(std::isinf(cam.fold_radius()));
  const Eigen::Vector2d p = cam.Distort({0.1, -0.2});
  EXPECT_NEAR(p.x(), 370, 1e-12);
  EXPECT_NEAR(p.y(), 140, 1e-12);
  const auto q = cam.Undistort({320, 240});
  ASSERT_TRUE(q);
  EXPECT_NEAR(q->norm(), 0, 1e-15);
}

TEST(Camera, UndistortInvertsDistortAndItsJacobian) {
  const Camera cam(Typical());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 639), v(0, 479);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector2d px(u(rng), v(rng));
    UndistortStatus st;
    Eigen::Matrix2d J;
    const auto q = cam.Undistort(px, &st, &J);
    ASSERT_TRUE(q) << ToString(st) << " at " << px.transpose();
    EXPECT_LT((cam.Distort(*q) - px).norm(), 1e-8);
    // J = d(ray)/d(pixel) against a central difference of Undistort itself.
    const double h = 1e-3;
    for (int c = 0; c < 2; ++c) {
      Eigen::Vector2d d = Eigen::Vector2d::Zero();
      d[c] = h;
      const Eigen::Vector2d fd = (*cam.Undistort(px + d) - *cam.Undistort(px - d)) / (2 * h);
      EXPECT_LT((fd - J.col(c)).norm(), 1e-8 * (1 + J.col(c).norm()));
    }
  }
}

TEST(Camera, DistortJacobianMatchesFiniteDifference) {
  const Camera cam(Typical());
  const Eigen::Vector2d q(0.31, -0.22);
  Eigen::Matrix2d J;
  cam.Distort(q, &J);
  const double h = 1e-6;
  for (int c = 0; c < 2; ++c) {
    Eigen::Vector2d d = Eigen::Vector2d::Zero();
    d[c] = h;
    const Eigen::Vector2d fd = (cam.Distort(q + d) - cam.Distort(q - d)) / (2 * h);
    EXPECT_LT((fd - J.col(c)).norm(), 1e-4);
  }
}

TEST(Camera, FoldRadiusIsWhereTheRadialSlopeVanishes) {
  CameraIntrinsics k = Typical();
  k.p1 = k.p2 = 0;
  k.k1 = -0.2;
  k.k2 = 0;
  k.k3 = -0.5;  // a strong k3: 1 - 0.6 r^2 - 3.5 r^6 = 0
  const Camera cam(k);
  const double r = cam.fold_radius();
  ASSERT_TRUE(std::isfinite(r));
  const double s = r * r;
  EXPECT_NEAR(1 + 3 * k.k1 * s + 7 * k.k3 * s * s * s, 0, 1e-9);
  // Just inside the fold the radial map still grows, just beyond it shrinks.
  auto radial = [&](double rr) { return cam.Distort({rr, 0}).x() - k.cx; };
  EXPECT_GT(radial(r * 0.999), radial(r * 0.998));
  EXPECT_LT(radial(r * 1.002), radial(r * 1.001));
}

TEST(Camera, MaskMarksFoldedPixelsOnly) {
  CameraIntrinsics k = Typical();
  k.p1 = k.p2 = 0;
  k.k1 = -0.2;
  k.k2 = 0;
  k.k3 = -0.5;
  const Camera cam(k);
  const ValidityMask m = BuildValidityMask(cam);
  ASSERT_EQ(m.valid.size(), 640u * 480u);
  // The image edge lies beyond the largest distorted radius: corners are masked, centre is not.
  EXPECT_FALSE(m.at(0, 0));
  EXPECT_FALSE(m.at(639, 479));
  EXPECT_TRUE(m.at(320, 240));
  EXPECT_GT(m.masked, 0);
  EXPECT_LT(m.masked, 640 * 480 / 2);
  int64_t count = 0;
  const double rmax_px = (cam.Distort({cam.fold_radius(), 0}).x() - k.cx) / k.fx;  // normalised
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      if (!m.at(u, v)) ++count;
      // Every valid pixel lies inside the largest distorted radius, every masked one outside it.
      const double rd = std::hypot((u - k.cx) / k.fx, (v - k.cy) / k.fy);
      if (std::abs(rd - rmax_px) > 1e-3) {
        EXPECT_EQ(m.at(u, v), rd < rmax_px) << u << "," << v;
      }
    }
  EXPECT_EQ(count, m.masked);
  const auto q = cam.Undistort({0, 0});
  EXPECT_FALSE(q);
}

TEST(Camera, TypicalCameraHasNoMaskedPixel) {
  const ValidityMask m = BuildValidityMask(Camera(Typical()));
  EXPECT_EQ(m.masked, 0);
}

TEST(Camera, ImageSizeIsLearnedOnceFromTheFirstImage) {
  CameraIntrinsics k = Typical();
  k.width = k.height = 0;
  Camera cam(k);
  EXPECT_FALSE(cam.HasImageSize());
  EXPECT_THROW(BuildValidityMask(cam), std::invalid_argument);
  std::string e;
  EXPECT_FALSE(cam.SetImageSize(0, 480, &e));
  EXPECT_TRUE(cam.SetImageSize(640, 480, &e));
  EXPECT_TRUE(cam.HasImageSize());
  EXPECT_TRUE(cam.SetImageSize(640, 480, &e));
  EXPECT_FALSE(cam.SetImageSize(320, 240, &e));
  EXPECT_NE(e.find("differs"), std::string::npos) << e;
  EXPECT_EQ(BuildValidityMask(cam).valid.size(), 640u * 480u);
}

}  // namespace
}  // namespace civnav::structured_light
