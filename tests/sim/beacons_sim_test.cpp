#include "civnav/sim/beacons_sim.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include <gtest/gtest.h>

namespace civnav::sim {
namespace {

BeaconScenario Clean() {
  BeaconScenario s;
  s.duration_s = 60;
  s.odometry.heading_bias_rad_per_s = 0;
  s.odometry.heading_bias_walk_rad_per_s_sqrt_s = 0;
  s.odometry.heading_noise_rad_per_sqrt_m = 0;
  s.odometry.scale_noise = 0;
  s.range_sigma_m = 0;
  return s;
}

double Distance(const SimBeacon& b, double x, double y) {
  return std::sqrt((b.x_m - x) * (b.x_m - x) + (b.y_m - y) * (b.y_m - y) + b.z_m * b.z_m);
}

TEST(SimulateBeacons, NoiseFreeOdometryIntegratesToTheTruthAndRangesAreExact) {
  BeaconScenario s = Clean();
  s.beacon_z_m = 1.5;
  const BeaconSimulation sim = SimulateBeacons(s);
  ASSERT_EQ(sim.beacons.size(), 8u);
  ASSERT_EQ(sim.odometry.size(), 300u);  // 60 s at 5 Hz
  double x = sim.start.x_m, y = sim.start.y_m, th = sim.start.theta_rad;
  for (const auto& o : sim.odometry) {
    x += std::cos(th) * o.increment.dx_m - std::sin(th) * o.increment.dy_m;
    y += std::sin(th) * o.increment.dx_m + std::cos(th) * o.increment.dy_m;
    th += o.increment.dtheta_rad;
    ASSERT_NEAR(x, o.truth.x_m, 1e-9);
    ASSERT_NEAR(y, o.truth.y_m, 1e-9);
  }
  ASSERT_FALSE(sim.ranges.empty());
  std::map<int, const SimBeacon*> by_id;
  for (const auto& b : sim.beacons) by_id[b.id] = &b;
  // The robot's ranging epochs fall on odometry steps (2 Hz of 5 Hz: every 0.5 s, not always).
  for (const auto& m : sim.ranges) {
    EXPECT_EQ(m.tag_id, -1);
    EXPECT_EQ(m.ranges.size(), 8u);  // all in range, none dropped
  }
  // The first epoch at 0.5 s: the robot has driven 0.5 m along the first lane.
  const auto& first = sim.ranges.front();
  EXPECT_EQ(first.utime, 500000);
  for (const auto& r : first.ranges) {
    EXPECT_NEAR(r.range_m, Distance(*by_id[r.beacon_id], s.margin_m + 0.5, s.margin_m), 1e-9);
  }
}

TEST(SimulateBeacons, SeededAndDeterministic) {
  BeaconScenario s;
  s.duration_s = 30;
  s.walkers = 2;
  s.nlos_probability = 0.2;
  s.dropout_probability = 0.1;
  const BeaconSimulation a = SimulateBeacons(s);
  const BeaconSimulation b = SimulateBeacons(s);
  s.seed = 2;
  const BeaconSimulation c = SimulateBeacons(s);
  ASSERT_EQ(a.ranges.size(), b.ranges.size());
  for (size_t i = 0; i < a.ranges.size(); ++i) {
    ASSERT_EQ(a.ranges[i].ranges.size(), b.ranges[i].ranges.size());
    for (size_t k = 0; k < a.ranges[i].ranges.size(); ++k) {
      EXPECT_EQ(a.ranges[i].ranges[k].range_m, b.ranges[i].ranges[k].range_m);
    }
  }
  EXPECT_NE(a.beacons[0].x_m, c.beacons[0].x_m);
  EXPECT_EQ(a.odometry.back().increment.dtheta_rad, b.odometry.back().increment.dtheta_rad);
}

TEST(SimulateBeacons, ScaleBiasNlosAndDropouts) {
  BeaconScenario s = Clean();
  s.range_scale = 1.03;
  s.range_bias_m = 0.2;
  s.nlos_probability = 0.3;
  s.nlos_max_excess_m = 2;
  s.dropout_probability = 0.25;
  s.walkers = 1;
  const BeaconSimulation sim = SimulateBeacons(s);
  std::map<int, const SimBeacon*> by_id;
  for (const auto& b : sim.beacons) by_id[b.id] = &b;
  size_t ranges = 0, nlos = 0, possible = 0;
  size_t tag_epoch = 0;
  for (const auto& m : sim.ranges) {
    double x = 0, y = 0;
    if (m.tag_id >= 0) {  // tag truth in the same order as its epochs
      while (sim.tag_truth[tag_epoch].utime != m.utime) ++tag_epoch;
      x = sim.tag_truth[tag_epoch].x_m;
      y = sim.tag_truth[tag_epoch].y_m;
    } else {
      continue;
    }
    possible += sim.beacons.size();
    for (const auto& r : m.ranges) {
      ++ranges;
      const double expected = 1.03 * Distance(*by_id[r.beacon_id], x, y) + 0.2;
      if (r.nlos) {
        ++nlos;
        EXPECT_GT(r.range_m, expected);
        EXPECT_LE(r.range_m, expected + 2 + 1e-9);
      } else {
        EXPECT_NEAR(r.range_m, expected, 1e-9);
      }
    }
  }
  ASSERT_GT(possible, 0u);
  const double kept = static_cast<double>(ranges) / static_cast<double>(possible);
  EXPECT_NEAR(kept, 0.75, 0.05);
  EXPECT_NEAR(static_cast<double>(nlos) / static_cast<double>(ranges), 0.3, 0.05);
}

TEST(SimulateBeacons, OneBeaconPerEpochAndMaxRange) {
  BeaconScenario s = Clean();
  s.one_beacon_per_epoch = true;
  s.max_range_m = 15;
  const BeaconSimulation sim = SimulateBeacons(s);
  ASSERT_FALSE(sim.ranges.empty());
  for (const auto& m : sim.ranges) {
    ASSERT_EQ(m.ranges.size(), 1u);
    EXPECT_LE(m.ranges[0].range_m, 15.0 + 1e-9);
  }
}

// The robot turns at its stated rate: corners on an arc of radius speed / rate, half turns on the
// spot at the path's ends; no step turns more than rate * dt, none moves farther than speed * dt,
// and the heading follows the direction of motion wherever the robot moves.
TEST(SimulateBeacons, TurnsAtTheStatedRate) {
  for (const double rate : {0.5, 0.2}) {
    BeaconScenario s = Clean();
    s.area_x_m = 20;
    s.area_y_m = 15;
    s.duration_s = 400;  // forth and back over the whole path (about 115 m) and again
    s.turn_rate_rad_s = rate;
    const BeaconSimulation sim = SimulateBeacons(s);
    const double dt = 1.0 / s.odometry_rate_hz;
    SimPose prev = sim.start;
    double turned = 0, max_turn = 0, max_step = 0, max_y = 0;
    int on_the_spot = 0;
    for (const auto& o : sim.odometry) {
      const double dth = std::fabs(o.increment.dtheta_rad);
      const double step = std::hypot(o.truth.x_m - prev.x_m, o.truth.y_m - prev.y_m);
      max_turn = std::max(max_turn, dth);
      max_step = std::max(max_step, step);
      turned += dth;
      on_the_spot += dth > 1e-9 && step < 1e-9;
      max_y = std::max(max_y, o.truth.y_m);
      if (step > 1e-6) {
        // The chord of an arc points at the mean of the two headings; a step that also turns on
        // the spot, or partly drives straight, lies within half the step's turn of it.
        const double chord = std::atan2(o.truth.y_m - prev.y_m, o.truth.x_m - prev.x_m);
        const double mid = prev.theta_rad + 0.5 * o.increment.dtheta_rad;
        EXPECT_LE(std::fabs(std::remainder(chord - mid, 2 * M_PI)), 0.5 * dth + 1e-9)
            << rate << " " << o.utime;
      }
      EXPECT_GE(o.truth.x_m, s.margin_m - 1e-9);
      EXPECT_LE(o.truth.x_m, s.area_x_m - s.margin_m + 1e-9);
      prev = o.truth;
    }
    EXPECT_LE(max_turn, rate * dt + 1e-9) << rate;
    EXPECT_GT(max_turn, 0.99 * rate * dt) << rate;  // it does turn at that rate
    EXPECT_LE(max_step, s.speed_m_s * dt + 1e-9) << rate;
    EXPECT_NEAR(max_y, 12, 1e-9) << rate;  // reached the last lane (y = 2, 7, 12)
    EXPECT_GT(on_the_spot, 0) << rate;     // the half turns at the ends
    EXPECT_GT(turned, 4 * M_PI) << rate;
  }
  BeaconScenario bad;
  bad.turn_rate_rad_s = 0;
  std::string error;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_NE(error.find("turn_rate_rad_s"), std::string::npos);
}

TEST(SimulateBeacons, InvalidScenarioThrows) {
  BeaconScenario s;
  s.nlos_probability = 2;
  std::string error;
  EXPECT_FALSE(s.IsValid(&error));
  EXPECT_NE(error.find("nlos_probability"), std::string::npos);
  EXPECT_THROW(SimulateBeacons(s), std::invalid_argument);
}

}  // namespace
}  // namespace civnav::sim
