// Simulator of range-only beacon SLAM data, with ground truth: a robot drives a lawn-mower path
// among ID'd beacons at known positions, its odometry degraded by OdometryDegrader (noise and a
// drifting heading bias), its radio ranging the beacons with Gaussian noise, a scale error and a
// bias, non-line-of-sight outliers (a positive excess) and dropouts; people walk between random
// waypoints carrying tags that range the beacons the same way. Deterministic for a given seed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "civnav/sim/odometry_degrade.h"

namespace civnav::sim {

struct SimBeacon {
  int32_t id = 0;
  double x_m = 0, y_m = 0, z_m = 0;
};

struct BeaconScenario {
  uint64_t seed = 1;
  int64_t start_utime = 0;
  double duration_s = 600;
  /// The site: beacons and walkers stay in [0, area_x_m] x [0, area_y_m].
  double area_x_m = 40, area_y_m = 30;
  /// Beacons: `beacon_count` drawn uniformly in the area (ids first_beacon_id, +1, ...) at
  /// height beacon_z_m (the tags are at z = 0).
  int beacon_count = 8;
  int32_t first_beacon_id = 0;
  double beacon_z_m = 0;
  /// Robot: lawn-mower lanes along x, lane_spacing_m apart, inset by margin_m, driven back and
  /// forth at speed_m_s; odometry at odometry_rate_hz. It turns at turn_rate_rad_s: a corner on
  /// an arc of radius speed_m_s / turn_rate_rad_s (on the spot where that arc does not fit into
  /// half of each neighbouring leg), and a half turn on the spot at each end of the path.
  double speed_m_s = 1.0;
  double turn_rate_rad_s = 0.5;
  double lane_spacing_m = 5;
  double margin_m = 2;
  double odometry_rate_hz = 5;
  OdometryDegradeOptions odometry;
  /// Ranges of every radio (the robot's and the tags'), each ranging epoch at range_rate_hz.
  double range_rate_hz = 2;
  /// false: every beacon within max_range_m in one message; true: one beacon per epoch, drawn at
  /// random among those in range (as the CMU Plaza radios report them).
  bool one_beacon_per_epoch = false;
  double max_range_m = 100;
  double range_sigma_m = 0.05;
  double range_scale = 1.0;  ///< measured = scale * true + bias + noise (+ NLOS excess)
  double range_bias_m = 0.0;
  double nlos_probability = 0;
  double nlos_max_excess_m = 3;  ///< excess uniform on (0, nlos_max_excess_m]
  double dropout_probability = 0;
  /// People with tags (tag ids 0, 1, ...), walking between random waypoints.
  int walkers = 0;
  double walker_speed_m_s = 1.2;
  double tag_rate_hz = 2;

  /// True when the scenario can be simulated; otherwise `error` names the field.
  bool IsValid(std::string* error) const;
};

struct SimPose {
  int64_t utime = 0;
  double x_m = 0, y_m = 0, theta_rad = 0;
};

struct SimOdometry {
  int64_t utime = 0;
  OdometryIncrement increment;  ///< measured (degraded), robot frame at the step's start
  SimPose truth;                ///< the true pose after the step
};

struct SimRange {
  int32_t beacon_id = 0;
  double range_m = 0;
  bool nlos = false;  ///< this range carries a non-line-of-sight excess
};

struct SimRanges {
  int64_t utime = 0;
  int32_t tag_id = -1;  ///< -1: the robot's radio
  std::vector<SimRange> ranges;
};

struct BeaconSimulation {
  std::vector<SimBeacon> beacons;
  SimPose start;                      ///< the robot's true start (the first odometry pose)
  std::vector<SimOdometry> odometry;  ///< in time order, the first step after `start`
  std::vector<SimRanges> ranges;      ///< robot and tags, in time order
  std::vector<SimPose> tag_truth;     ///< each tag at each of its ranging epochs (id in tag_ids)
  std::vector<int32_t> tag_ids;       ///< parallel to tag_truth
};

/// Throws std::invalid_argument when the scenario is not valid.
BeaconSimulation SimulateBeacons(const BeaconScenario& s);

}  // namespace civnav::sim
