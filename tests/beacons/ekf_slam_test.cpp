// EkfSlam (ekf_slam.h): converges on a seeded simulated run with a consistent covariance, gates
// and counts an outlier range, counts bad input without ever holding a non-finite value.
#include "civnav/beacons/ekf_slam.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>

#include "beacon_sim.h"
#include "civnav/beacons/align.h"

namespace civnav::beacons {
namespace {

using testing::FourBeacons;
using testing::SimOptions;
using testing::SimRun;
using testing::Simulate;

EkfSlamSettings Settings() {
  EkfSlamSettings s;
  s.shared.range.sigma_m = 0.05;
  s.shared.init.sigma_m = 0.05;
  s.shared.calibration.enabled = false;
  return s;
}

// Feeds a simulated run; the mean NEES of the pose (x, y, theta; 3 dof) over every step.
double Feed(EkfSlam& ekf, const SimRun& run) {
  double nees = 0.0;
  size_t steps = 0;
  for (const auto& e : run.events) {
    if (e.is_range) {
      ekf.Ranges(e.utime, {e.range});
      continue;
    }
    EXPECT_TRUE(ekf.Odometry(e.utime, e.dx, e.dy, e.dtheta));
    ++steps;
    const Pose2 p = ekf.BestPose(), t = run.truth[steps];
    const std::array<double, 9> c = ekf.PoseCovariance();
    const double ex = p.x - t.x, ey = p.y - t.y, et = std::remainder(p.theta - t.theta, 2 * M_PI);
    // e^T C^-1 e for the 3x3 symmetric C (cofactor inverse).
    const double a = c[0], b = c[1], cc = c[2], d = c[4], f = c[5], g = c[8];
    const double det = a * (d * g - f * f) - b * (b * g - f * cc) + cc * (b * f - d * cc);
    const double i00 = (d * g - f * f) / det, i01 = (cc * f - b * g) / det,
                 i02 = (b * f - cc * d) / det, i11 = (a * g - cc * cc) / det,
                 i12 = (b * cc - a * f) / det, i22 = (a * d - b * b) / det;
    nees += i00 * ex * ex + i11 * ey * ey + i22 * et * et +
            2 * (i01 * ex * ey + i02 * ex * et + i12 * ey * et);
  }
  return nees / static_cast<double>(steps);
}

TEST(EkfSlam, ConvergesToTheTruthWithASaneNees) {
  SimOptions o;
  o.seed = 3;
  const auto beacons = FourBeacons();
  const SimRun run = Simulate(beacons, o);
  EkfSlam ekf(Settings());
  const double pose_nees = Feed(ekf, run);
  std::map<int32_t, BeaconEstimate> map;
  for (const BeaconEstimate& e : ekf.Map()) map[e.id] = e;
  ASSERT_EQ(map.size(), beacons.size());
  double beacon_nees = 0.0;
  std::vector<std::pair<double, double>> est, truth;
  for (const auto& b : beacons) {
    const BeaconEstimate& e = map.at(b.id);
    ASSERT_EQ(e.state, BeaconState::kConverged) << b.id;
    const double ex = e.x - b.x, ey = e.y - b.y;
    // The run starts at the true pose, so the frames agree but for the rotation about the start
    // that range-only data cannot observe (the odometry's heading drift): 0.5 m here.
    EXPECT_LT(std::hypot(ex, ey), 0.5) << b.id << ": (" << e.x << ", " << e.y << ")";
    est.push_back({e.x, e.y});
    truth.push_back({b.x, b.y});
    const double det = e.sxx * e.syy - e.sxy * e.sxy;
    ASSERT_GT(det, 0.0);
    beacon_nees += (e.syy * ex * ex - 2 * e.sxy * ex * ey + e.sxx * ey * ey) / det;
  }
  beacon_nees /= static_cast<double>(beacons.size());
  // The map's shape: within 5 cm RMS of the truth after a rigid SE(2) fit.
  Rigid2 fit;
  double rms = 0.0;
  ASSERT_TRUE(FitRigid2(est, truth, &fit, &rms));
  EXPECT_LT(rms, 0.05);
  const Pose2 end = ekf.BestPose(), truth_end = run.truth.back();
  EXPECT_LT(std::hypot(end.x - truth_end.x, end.y - truth_end.y), 0.5);
  // Sane: neither overconfident (a mean far above the dof) nor uninformative (far below it).
  EXPECT_GT(pose_nees, 0.1);
  EXPECT_LT(pose_nees, 3.0 * 3);
  EXPECT_GT(beacon_nees, 0.02);
  EXPECT_LT(beacon_nees, 3.0 * 2);
  EXPECT_EQ(ekf.failed_updates(), 0u);
  std::printf("pose NEES %.3f (3 dof), beacon NEES %.3f (2 dof), SE(2) RMS %.4f m, gated %llu\n",
              pose_nees, beacon_nees, rms, static_cast<unsigned long long>(ekf.gated()));
  EXPECT_EQ(ekf.BestPath().size(), ekf.PathTimes().size());
  EXPECT_EQ(ekf.BestPath().size(), run.truth.size());
}

TEST(EkfSlam, AnOutlierRangeIsGatedAndCounted) {
  SimOptions o;
  o.seed = 4;
  o.laps = 2;
  const auto beacons = FourBeacons();
  EkfSlam ekf(Settings());
  Feed(ekf, Simulate(beacons, o));
  const uint64_t gated = ekf.gated(), ranges = ekf.counters().ranges;
  const std::vector<BeaconEstimate> before = ekf.Map();
  const Pose2 p = ekf.BestPose();
  const auto& b = beacons[0];
  const double d = std::hypot(b.x - p.x, b.y - p.y);
  EXPECT_EQ(ekf.Ranges(99000000, {{b.id, d + 4.0}}), 1);  // NLOS: 4 m long
  EXPECT_EQ(ekf.gated(), gated + 1);
  EXPECT_EQ(ekf.counters().ranges, ranges + 1);
  const std::vector<BeaconEstimate> after = ekf.Map();
  ASSERT_EQ(after.size(), before.size());
  for (size_t i = 0; i < after.size(); ++i) {
    EXPECT_EQ(after[i].x, before[i].x);  // not used: the state is unchanged
    EXPECT_EQ(after[i].y, before[i].y);
  }
  EXPECT_EQ(ekf.Ranges(99100000, {{b.id, d + 0.01}}), 1);  // a good one is used
  EXPECT_EQ(ekf.gated(), gated + 1);
}

TEST(EkfSlam, BadInputIsCountedAndNothingNonFiniteIsHeld) {
  EkfSlam ekf(Settings());
  ekf.SetInitialPose({1.0, 2.0, 0.5}, 1000);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(ekf.Odometry(2000, nan, 0.0, 0.0));
  EXPECT_FALSE(ekf.Odometry(3000, 100.0, 0.0, 0.0));  // a jump
  EXPECT_EQ(ekf.counters().nonfinite_odometry, 1u);
  EXPECT_EQ(ekf.counters().odometry_jump, 1u);
  EXPECT_EQ(ekf.Ranges(4000, {{1, nan}, {1, -2.0}, {1, 1e6}}), 0);
  EXPECT_EQ(ekf.counters().nonfinite_range, 1u);
  EXPECT_EQ(ekf.counters().bad_range, 2u);
  EkfSlamSettings closed = Settings();
  closed.shared.new_beacons = false;
  EkfSlam fixed(closed);
  EXPECT_EQ(fixed.Ranges(4000, {{1, 5.0}}), 0);
  EXPECT_EQ(fixed.counters().unknown_beacon, 1u);
  // One range per beacon from one place only: never trilaterated, reported as gathering.
  for (int k = 0; k < 20; ++k) ekf.Ranges(5000 + k, {{7, 5.0}});
  const std::vector<BeaconEstimate> map = ekf.Map();
  ASSERT_EQ(map.size(), 1u);
  EXPECT_EQ(map[0].state, BeaconState::kGathering);
  EXPECT_EQ(ekf.StateSize(), 5u);
  for (double v : ekf.Covariance()) EXPECT_TRUE(std::isfinite(v));
  for (double v : ekf.PoseCovariance()) EXPECT_TRUE(std::isfinite(v));
  EXPECT_EQ(ekf.BestPath().size(), 1u);  // the start pose; the refused increments added nothing
  EkfSlamSettings bad = Settings();
  bad.gate_chi2 = -1.0;
  EXPECT_THROW(EkfSlam{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace civnav::beacons
