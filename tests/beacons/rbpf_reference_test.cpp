// RbpfReference (rbpf_reference.h): MRPT's CMetricMapBuilderRBPF in-process, fed a seeded
// simulated run with non-finite, negative and too long ranges, non-finite odometry and jumps
// mixed in: all counted before MRPT sees them, no abort, every output finite.
#include "civnav/beacons/rbpf_reference.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "beacon_sim.h"

namespace civnav::beacons {
namespace {

const char* const kIni = "/usr/share/mrpt/config_files/rbpf-slam/RO-SLAM_simulatedData_MC.ini";

TEST(RbpfReference, BadInputIsCountedBeforeMrptAndNothingNonFiniteComesOut) {
  if (!std::filesystem::exists(kIni)) GTEST_SKIP() << kIni << " absent (package mrpt-common)";
  testing::SimOptions o;
  o.laps = 1;
  o.width_m = 8;
  o.height_m = 6;
  o.seed = 5;
  const std::vector<testing::SimBeacon> beacons = {{1, -2.0, 3.0}, {2, 9.0, -2.0}, {3, 4.0, 8.0}};
  const testing::SimRun run = testing::Simulate(beacons, o);
  RbpfSettings s;
  s.mrpt_ini = kIni;
  s.seed = 3;
  RbpfReference rbpf(s);
  rbpf.SetInitialPose({0, 0, 0}, 1000, {});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::array<double, 9> cov = {1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 1e-5};
  size_t accepted = 0, k = 0;
  for (const auto& e : run.events) {
    if (e.is_range) {
      rbpf.Ranges(e.utime, {e.range}, 0.05);
      continue;
    }
    if (++k == 20) {
      EXPECT_FALSE(rbpf.Odometry(e.utime, nan, 0, 0, cov));
      EXPECT_FALSE(rbpf.Odometry(e.utime, 0.1, 0, 0, {nan, 0, 0, 0, 0, 0, 0, 0, 0}));
      EXPECT_FALSE(rbpf.Odometry(e.utime, 50.0, 0, 0, cov));  // a jump
      EXPECT_EQ(rbpf.Ranges(e.utime, {{1, nan}, {2, -1.0}, {3, 1e4}}, 0.05), 0);
      // A gap: the next increment comes 30 s later; MRPT sees an ordinary action.
    }
    EXPECT_TRUE(rbpf.Odometry(e.utime + (k >= 20 ? 30000000 : 0), e.dx, e.dy, e.dtheta, cov));
    ++accepted;
  }
  rbpf.Finish();
  EXPECT_EQ(rbpf.counters().nonfinite_odometry, 2u);
  EXPECT_EQ(rbpf.counters().odometry_jump, 1u);
  EXPECT_EQ(rbpf.counters().nonfinite_range, 1u);
  EXPECT_EQ(rbpf.counters().bad_range, 2u);
  EXPECT_EQ(rbpf.failed_steps(), 0u) << rbpf.LastError();
  EXPECT_EQ(rbpf.ParticleCount(), 10u);  // the ini's sampleSize
  const std::vector<Pose2> path = rbpf.BestPath();
  ASSERT_EQ(path.size(), accepted + 1);
  EXPECT_EQ(rbpf.PathTimes().size(), path.size());
  for (const Pose2& p : path) EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y));
  const std::vector<BeaconEstimate> map = rbpf.Map();
  ASSERT_EQ(map.size(), 3u);
  for (const BeaconEstimate& e : map) {
    EXPECT_NE(e.state, BeaconState::kGathering) << e.id;
    EXPECT_TRUE(std::isfinite(e.x) && std::isfinite(e.y) && std::isfinite(e.sxx)) << e.id;
  }
  for (double v : rbpf.PoseCovariance()) EXPECT_TRUE(std::isfinite(v));
  const Pose2 end = rbpf.BestPose();
  EXPECT_TRUE(std::isfinite(end.x) && std::isfinite(end.theta));
}

TEST(RbpfReference, AnUnreadableIniIsRefused) {
  RbpfSettings s;
  s.mrpt_ini = "/nonexistent/rbpf.ini";
  EXPECT_THROW(RbpfReference{s}, std::invalid_argument);
}

}  // namespace
}  // namespace civnav::beacons
