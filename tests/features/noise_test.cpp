#include "civnav/features/noise.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

namespace civnav::features {
namespace {

TEST(LidarPoint, BeamConventionIsCounterClockwiseFromForward) {
  const ProfilePoint ahead = LidarPoint(2.0, 0.0, 7);
  EXPECT_NEAR(ahead.x_m, 0.0, 1e-12);
  EXPECT_NEAR(ahead.z_m, 2.0, 1e-12);
  EXPECT_EQ(ahead.column, 7);
  // +90 deg (counter-clockwise, to the left) is -x_p.
  const ProfilePoint left = LidarPoint(2.0, M_PI / 2, 0);
  EXPECT_NEAR(left.x_m, -2.0, 1e-12);
  EXPECT_NEAR(left.z_m, 0.0, 1e-12);
}

TEST(NoiseModel, LidarSigmaIsAPlusBRangeWithQuantisation) {
  const NoiseModel m = NoiseModel::Lidar(0.01, 0.002, 0.01);
  const ProfilePoint p = LidarPoint(5.0, 0.3, 0);
  const double s = 0.01 + 0.002 * 5.0;
  EXPECT_NEAR(m.Sigma(p), std::sqrt(s * s + 0.01 * 0.01 / 12), 1e-12);
  // The covariance's major axis is the beam, with that sigma.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(m.Covariance(p));
  const Eigen::Vector2d beam = Eigen::Vector2d(p.x_m, p.z_m).normalized();
  EXPECT_NEAR(std::sqrt(eig.eigenvalues()(1)), m.Sigma(p), 1e-12);
  EXPECT_NEAR(std::abs(eig.eigenvectors().col(1).dot(beam)), 1.0, 1e-9);
  EXPECT_LT(std::sqrt(eig.eigenvalues()(0)), 1e-2 * m.Sigma(p));
}

TEST(NoiseModel, LidarAngleNoiseIsAcrossTheBeam) {
  const NoiseModel m = NoiseModel::Lidar(0.01, 0, 0, 0.001);
  const ProfilePoint p = LidarPoint(10.0, -0.4, 0);
  const Eigen::Vector2d beam = Eigen::Vector2d(p.x_m, p.z_m).normalized();
  const Eigen::Vector2d across(-beam.y(), beam.x());
  EXPECT_NEAR(across.dot(m.Covariance(p) * across), 0.01 * 0.01, 1e-12);  // (10 m * 1 mrad)^2
}

TEST(NoiseModel, StructuredLightNoiseIsAlongTheRayFromTheCameraCentre) {
  const Eigen::Vector2d c(0.1, -0.05);
  const NoiseModel m = NoiseModel::StructuredLight(0.2, c);
  ProfilePoint p;
  p.x_m = 0.6;
  p.z_m = 1.5;
  p.resolution_m = 0.03;
  EXPECT_NEAR(m.Sigma(p), 0.006, 1e-15);
  const Eigen::Vector2d ray = (Eigen::Vector2d(0.6, 1.5) - c).normalized();
  EXPECT_NEAR(ray.dot(m.Covariance(p) * ray), 0.006 * 0.006, 1e-12);
  const Eigen::Vector2d across(-ray.y(), ray.x());
  EXPECT_NEAR(across.dot(m.Covariance(p) * across), std::pow(0.006e-3, 2), 1e-15);
  EXPECT_TRUE(m.Origin().isApprox(c));
}

// The extractor's batch form gives each point's Sigma and Covariance exactly (both kinds, a point
// at the ray origin included).
TEST(NoiseModel, DescribeAllMatchesSigmaAndCovariance) {
  const NoiseModel models[] = {NoiseModel::Lidar(0.005, 0.002, 0.01, 0.001),
                               NoiseModel::StructuredLight(0.1, Eigen::Vector2d(0.02, -0.01))};
  for (const NoiseModel& m : models) {
    std::vector<double> x = {0.0, 0.3, -1.2, 2.5, 0.02}, z = {0.0, 1.1, 3.0, 0.4, -0.01};
    std::vector<double> res = {0.01, 0.02, 0.15, 0.003, 0.01};
    const size_t n = x.size();
    std::vector<double> range(n), sigma(n), cxx(n), cxz(n), czz(n);
    m.DescribeAll(n, x.data(), z.data(), res.data(), range.data(), sigma.data(), cxx.data(),
                  cxz.data(), czz.data());
    for (size_t i = 0; i < n; ++i) {
      ProfilePoint p;
      p.x_m = x[i];
      p.z_m = z[i];
      p.resolution_m = res[i];
      EXPECT_EQ(sigma[i], m.Sigma(p));
      const Eigen::Matrix2d c = m.Covariance(p);
      EXPECT_EQ(cxx[i], c(0, 0));
      EXPECT_EQ(cxz[i], c(0, 1));
      EXPECT_EQ(czz[i], c(1, 1));
      EXPECT_EQ(range[i], (Eigen::Vector2d(x[i], z[i]) - m.Origin()).norm());
      EXPECT_GT(c.determinant(), 0.0);
    }
  }
}

TEST(NoiseModel, IsValidNamesTheField) {
  std::string error;
  EXPECT_TRUE(NoiseModel::Lidar(0.01, 0, 0).IsValid(&error));
  EXPECT_FALSE(NoiseModel::Lidar(-0.01, 0, 0).IsValid(&error));
  EXPECT_NE(error.find("a_m = -0.01"), std::string::npos) << error;
  EXPECT_FALSE(NoiseModel::Lidar(0, 0, 0).IsValid(&error));
  EXPECT_FALSE(NoiseModel::StructuredLight(0, Eigen::Vector2d::Zero()).IsValid(&error));
  EXPECT_NE(error.find("sigma_px"), std::string::npos) << error;
  EXPECT_FALSE(NoiseModel::StructuredLight(0.1, Eigen::Vector2d(NAN, 0)).IsValid(&error));
}

}  // namespace
}  // namespace civnav::features
