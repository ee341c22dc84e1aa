#include "civnav/sim/odometry_degrade.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace civnav::sim {
namespace {

std::vector<OdometryIncrement> DegradeSteps(const OdometryDegradeOptions& o, int steps) {
  OdometryDegrader d(o);
  std::vector<OdometryIncrement> out;
  for (int i = 0; i < steps; ++i) out.push_back(d.Degrade({0.2, 0.01, 0.001 * (i % 7)}, 0.2));
  return out;
}

TEST(OdometryDegrader, SameSeedSameOutputOtherSeedOther) {
  OdometryDegradeOptions o;
  o.seed = 7;
  const auto a = DegradeSteps(o, 100);
  const auto b = DegradeSteps(o, 100);
  o.seed = 8;
  const auto c = DegradeSteps(o, 100);
  int differ = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].dx_m, b[i].dx_m);
    EXPECT_EQ(a[i].dy_m, b[i].dy_m);
    EXPECT_EQ(a[i].dtheta_rad, b[i].dtheta_rad);
    differ += a[i].dtheta_rad != c[i].dtheta_rad;
  }
  EXPECT_EQ(differ, 100);
}

TEST(OdometryDegrader, ZeroModelIsTheIdentity) {
  OdometryDegradeOptions o;
  o.heading_bias_rad_per_s = 0;
  o.heading_bias_walk_rad_per_s_sqrt_s = 0;
  o.heading_noise_rad_per_sqrt_m = 0;
  o.scale_noise = 0;
  OdometryDegrader d(o);
  const OdometryIncrement r = d.Degrade({0.3, -0.1, 0.05}, 0.2);
  EXPECT_DOUBLE_EQ(r.dx_m, 0.3);
  EXPECT_DOUBLE_EQ(r.dy_m, -0.1);
  EXPECT_DOUBLE_EQ(r.dtheta_rad, 0.05);
}

TEST(OdometryDegrader, BiasAloneTurnsAtItsRateAndRotatesByHalfTheError) {
  OdometryDegradeOptions o;
  o.heading_bias_walk_rad_per_s_sqrt_s = 0;
  o.heading_noise_rad_per_sqrt_m = 0;
  o.scale_noise = 0;
  o.heading_bias_rad_per_s = 0.01;
  OdometryDegrader d(o);
  EXPECT_DOUBLE_EQ(std::fabs(d.bias_rad_per_s()), 0.01);
  const OdometryIncrement r = d.Degrade({1.0, 0.0, 0.0}, 2.0);
  const double e = d.bias_rad_per_s() * 2.0;
  EXPECT_NEAR(r.dtheta_rad, e, 1e-15);
  EXPECT_NEAR(r.dx_m, std::cos(e / 2), 1e-15);
  EXPECT_NEAR(r.dy_m, std::sin(e / 2), 1e-15);
  // A standing robot (no distance, no time) is not moved.
  const OdometryIncrement still = d.Degrade({0, 0, 0}, 0);
  EXPECT_EQ(still.dx_m, 0.0);
  EXPECT_EQ(still.dtheta_rad, 0.0);
}

TEST(OdometryDegrader, InvalidOptionsAreNamed) {
  OdometryDegradeOptions o;
  o.scale_noise = -1;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("scale_noise"), std::string::npos);
  EXPECT_THROW(OdometryDegrader{o}, std::invalid_argument);
}

}  // namespace
}  // namespace civnav::sim
