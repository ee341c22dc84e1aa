#include "civnav/sim/displacement_sim.h"

#include <gtest/gtest.h>

#include <cmath>

namespace civnav::sim {
namespace {

using displacement::ModuleGeometry;
using displacement::Screen;

DisplacementScenario Scenario(int modules) {
  DisplacementScenario s;
  s.modules = modules;
  s.duration_s = 10;
  s.rate_hz = 10;
  ModuleMotion m;
  m.base << 0.1, 1.02, 100, 0.001, 0.002, 0.003;
  m.amplitude << 0.01, 0, 0, 0, 0, 0;
  m.omega_rad_s << 0.1, 0, 0, 0, 0, 0;
  s.motion.assign(static_cast<size_t>(modules), m);
  return s;
}

TEST(DisplacementSim, FramesInTimeOrderWithTheTrueMotion) {
  const auto frames = SimulateDisplacement({ModuleGeometry::Paper()}, Scenario(2));
  ASSERT_EQ(frames.size(), 101u * 2);
  for (size_t i = 1; i < frames.size(); ++i) EXPECT_GE(frames[i].utime, frames[i - 1].utime);
  const SimFrame& f = frames[2 * 50 + 1];  // t = 5 s, module 1
  EXPECT_EQ(f.module, 1);
  EXPECT_EQ(f.utime - frames[0].utime, 5000000);
  EXPECT_NEAR(f.truth[0], 0.1 + 0.01 * std::sin(0.5), 1e-15);
  EXPECT_EQ(f.observation.spots.size(), 4u);
}

TEST(DisplacementSim, UniformNoiseHasTheRightSpreadAndSigma) {
  DisplacementScenario s = Scenario(1);
  s.duration_s = 200;  // 2001 frames x 8 coordinates
  const auto frames = SimulateDisplacement({ModuleGeometry::Paper()}, s);
  double sum_sq = 0, max_abs = 0;
  size_t n = 0;
  for (const auto& f : frames) {
    const auto exact = displacement::PredictAll(ModuleGeometry::Paper(), f.truth, 0.0);
    for (size_t k = 0; k < exact.spots.size(); ++k) {
      const Eigen::Vector2d e = f.observation.spots[k].uv_m - exact.spots[k].uv_m;
      sum_sq += e.squaredNorm();
      max_abs = std::max(max_abs, e.cwiseAbs().maxCoeff());
      n += 2;
      EXPECT_NEAR(f.observation.spots[k].sigma_m, 0.001 / std::sqrt(3.0), 1e-15);
    }
  }
  EXPECT_LE(max_abs, 0.001);
  EXPECT_GT(max_abs, 0.00099);
  // Variance a^2/3 within 3% for ~16000 samples.
  EXPECT_NEAR(sum_sq / n, 1e-6 / 3.0, 0.03 * 1e-6 / 3.0);
}

TEST(DisplacementSim, SameSeedSameFramesOtherSeedOtherNoise) {
  const auto a = SimulateDisplacement({ModuleGeometry::Paper()}, Scenario(1));
  const auto b = SimulateDisplacement({ModuleGeometry::Paper()}, Scenario(1));
  DisplacementScenario other = Scenario(1);
  other.seed = 2;
  const auto c = SimulateDisplacement({ModuleGeometry::Paper()}, other);
  EXPECT_EQ(a[7].observation.spots[2].uv_m, b[7].observation.spots[2].uv_m);
  EXPECT_NE(a[7].observation.spots[2].uv_m, c[7].observation.spots[2].uv_m);
}

TEST(DisplacementSim, DropsSpotsAndUsesEachModulesGeometry) {
  DisplacementScenario s = Scenario(2);
  s.drop_probability = 0.25;
  std::vector<ModuleGeometry> g(2, ModuleGeometry::Paper());
  g[1].distance_meter = displacement::DistanceMeter{};
  s.range_noise_m = 0.002;
  const auto frames = SimulateDisplacement(g, s);
  size_t spots = 0, ranges_0 = 0, ranges_1 = 0;
  for (const auto& f : frames) {
    spots += f.observation.spots.size();
    (f.module == 0 ? ranges_0 : ranges_1) += f.observation.range_m ? 1 : 0;
  }
  const double kept = static_cast<double>(spots) / (frames.size() * 4.0);
  EXPECT_NEAR(kept, 0.75, 0.05);
  EXPECT_EQ(ranges_0, 0u);
  EXPECT_EQ(ranges_1, frames.size() / 2);
  EXPECT_THROW(SimulateDisplacement(std::vector<ModuleGeometry>(3, ModuleGeometry::Paper()), s),
               std::invalid_argument);
  s.drop_probability = 1.0;
  EXPECT_THROW(SimulateDisplacement(g, s), std::invalid_argument);
}

TEST(DisplacementSim, ZMovesAlongTheBeamsAndOnlyTheMeterSeesIt) {
  DisplacementScenario s = Scenario(2);
  for (auto& m : s.motion) {
    m.base[displacement::kTheta] = m.base[displacement::kPhi] = 0;  // spots then ignore z exactly
    m.z_drift_m_per_s = 0.002;  // 2 mm/s
    m.z_amplitude_m = 0.01;
    m.z_period_s = 8;
  }
  std::vector<ModuleGeometry> g(2, ModuleGeometry::Paper());
  g[1].distance_meter = displacement::DistanceMeter{};
  s.range_noise_m = 0;
  s.noise_m = 0;
  const auto frames = SimulateDisplacement(g, s);
  const SimFrame& f = frames[2 * 20 + 1];  // t = 2 s, module 1
  ASSERT_EQ(f.module, 1);
  EXPECT_NEAR(f.truth[displacement::kZ], 100 + 0.004 + 0.01 * std::sin(2 * M_PI * 2 / 8), 1e-12);
  // The meter reads the moved distance; the parallel beams' spots do not depend on z at all.
  ASSERT_TRUE(f.observation.range_m);
  double range = 0;
  ASSERT_TRUE(displacement::PredictRange(g[1], f.truth, &range, nullptr));
  EXPECT_NEAR(*f.observation.range_m, range, 1e-12);
  EXPECT_NEAR(*f.observation.range_m, 100.014, 1e-3);
  Vector6 held = f.truth;
  held[displacement::kZ] = 100;
  const auto at_nominal = displacement::PredictAll(g[1], held, 0.0);
  for (size_t k = 0; k < at_nominal.spots.size(); ++k)
    EXPECT_NEAR((at_nominal.spots[k].uv_m - f.observation.spots[k].uv_m).norm(), 0, 1e-12);
  s.motion[0].z_period_s = 0;
  EXPECT_THROW(SimulateDisplacement(g, s), std::invalid_argument);
}

}  // namespace
}  // namespace civnav::sim
