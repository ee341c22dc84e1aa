#include "civnav/beacons/range_model.h"

#include <gtest/gtest.h>

#include <cmath>

namespace civnav::beacons {
namespace {

TEST(RangeModel, JacobianMatchesNumericalDerivative) {
  const RangeModel m{1.5, 0.1, 0.05, 100.0};
  const RangeCalibration cal{1.03, 0.2};
  const Pose2 robot{1.0, -2.0, 0.3};
  const double bx = 7.0, by = 4.0, h = 1e-6;
  const RangePrediction p = PredictRange(robot, bx, by, m, cal);
  const double nx = (PredictRange(robot, bx + h, by, m, cal).range_m -
                     PredictRange(robot, bx - h, by, m, cal).range_m) /
                    (2 * h);
  const double ny = (PredictRange(robot, bx, by + h, m, cal).range_m -
                     PredictRange(robot, bx, by - h, m, cal).range_m) /
                    (2 * h);
  EXPECT_NEAR(p.dh_dx, nx, 1e-7);
  EXPECT_NEAR(p.dh_dy, ny, 1e-7);
  EXPECT_NEAR(p.range_m, 1.03 * std::sqrt(36.0 + 36.0 + 2.25) + 0.2, 1e-12);
}

TEST(RangeModel, WeightIsEquationSevenWithoutOutliers) {
  const RangeModel m{0.0, 0.2, 0.0, 100.0};
  Beacon b;
  b.x = 10, b.y = 0, b.sxx = 0.5, b.sxy = 0.1, b.syy = 0.3;
  const Pose2 robot{0, 0, 0};
  // H = [1 0] here: Z = sxx + sigma^2.
  const double z = 10.4, Z = 0.5 + 0.04, nu = 0.4;
  Beacon c = b;
  RangeCalibration cal;
  const RangeUpdate u = UpdateBeacon(c, robot, z, m, cal);
  EXPECT_NEAR(u.log_likelihood, -0.5 * std::log(2 * M_PI * Z) - 0.5 * nu * nu / Z, 1e-12);
  ASSERT_TRUE(u.applied);
  // Kalman update: x += sxx/Z nu, sxx -= sxx^2/Z, sxy -= sxx sxy / Z.
  EXPECT_NEAR(c.x, 10 + 0.5 / Z * nu, 1e-12);
  EXPECT_NEAR(c.y, 0.1 / Z * nu, 1e-12);
  EXPECT_NEAR(c.sxx, 0.5 - 0.25 / Z, 1e-12);
  EXPECT_NEAR(c.sxy, 0.1 - 0.05 / Z, 1e-12);
  EXPECT_NEAR(c.syy, 0.3 - 0.01 / Z, 1e-12);
  EXPECT_EQ(c.updates, 1u);
}

TEST(RangeModel, OutlierIsBoundedAndLeavesTheBeacon) {
  const RangeModel m{0.0, 0.1, 0.05, 100.0};
  Beacon b;
  b.x = 10, b.sxx = b.syy = 0.01;
  Beacon c = b;
  RangeCalibration cal;
  const RangeUpdate u = UpdateBeacon(c, Pose2{}, 30.0, m, cal);
  EXPECT_FALSE(u.applied);
  EXPECT_LT(u.inlier_prob, 1e-6);
  EXPECT_NEAR(u.log_likelihood, std::log(0.05 / 100.0), 1e-6);  // the uniform floor
  EXPECT_EQ(c.x, b.x);
  EXPECT_EQ(c.updates, 0u);
  // A good reading is mostly Gaussian.
  const RangeUpdate g = UpdateBeacon(c, Pose2{}, 10.05, m, cal);
  EXPECT_TRUE(g.applied);
  EXPECT_GT(g.inlier_prob, 0.99);
}

TEST(RangeModel, NonFiniteRangeChangesNothing) {
  const RangeModel m{0.0, 0.1, 0.05, 100.0};
  Beacon b;
  b.x = 10, b.sxx = b.syy = 0.01;
  Beacon c = b;
  RangeCalibration cal;
  const RangeUpdate u = UpdateBeacon(c, Pose2{}, std::nan(""), m, cal);
  EXPECT_FALSE(u.applied);
  EXPECT_TRUE(std::isinf(u.log_likelihood));
  EXPECT_EQ(c.x, 10.0);
}

TEST(RangeModel, CalibrationIsUpdatedJointly) {
  // Beacon known exactly: the whole innovation goes to (scale, bias), by their prior covariance.
  const RangeModel m{0.0, 0.1, 0.0, 100.0};
  Beacon b;
  b.x = 10, b.sxx = b.syy = 1e-12;
  RangeCalibration cal;
  cal.s_ss = 0.01, cal.s_bb = 0.04;
  const RangeUpdate u = UpdateBeacon(b, Pose2{}, 10.5, m, cal);
  ASSERT_TRUE(u.applied);
  // H_c = [10, 1]: Z = 100 * 0.01 + 0.04 + 0.01 = 1.05.
  EXPECT_NEAR(u.innovation_var, 1.05, 1e-9);
  EXPECT_NEAR(cal.scale, 1.0 + 0.1 / 1.05 * 0.5, 1e-9);
  EXPECT_NEAR(cal.bias_m, 0.04 / 1.05 * 0.5, 1e-9);
  EXPECT_NEAR(cal.s_ss, 0.01 - 0.01 / 1.05, 1e-9);
  EXPECT_NEAR(cal.s_sb, -0.004 / 1.05, 1e-9);
  EXPECT_NEAR(b.x, 10.0, 1e-9);
}

}  // namespace
}  // namespace civnav::beacons
