// The interface beacon-slam's baselines share ([map] mode = ekf, rbpf): an estimator of the robot
// path and the beacon map from odometry increments and the robot radio's ranges, with the same
// inputs, outputs and rejection counters as BeaconSlam (slam.h), so that the program publishes
// and writes the same things whichever runs and civnav-eval scores them identically.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "civnav/beacons/range_model.h"
#include "civnav/beacons/slam.h"
#include "civnav/beacons/store.h"

namespace civnav::beacons {

class SlamBaseline {
 public:
  virtual ~SlamBaseline() = default;

  /// The robot's start (map frame); before any input.
  /// `covariance`: that of the first odometry message (a zero increment at the start pose), which
  /// MRPT's RBPF processes as its first action.
  virtual void SetInitialPose(const Pose2& world_T_robot, int64_t utime,
                              const std::array<double, 9>& covariance) = 0;
  /// An odometry increment (robot frame at the start of the step) and its covariance (row-major,
  /// dx dy dtheta; all zero: not given). False when rejected (counted in counters()).
  virtual bool Odometry(int64_t utime, double dx_m, double dy_m, double dtheta_rad,
                        const std::array<double, 9>& covariance) = 0;
  /// Ranges taken at one instant, `sigma_m` the radio's stated noise (0: not given). Returns how
  /// many were used; the others are counted (nonfinite_range, bad_range, unknown_beacon).
  virtual int Ranges(int64_t utime, const std::vector<RangeReading>& ranges, double sigma_m) = 0;
  /// Processes what is still pending (the end of the input).
  virtual void Finish() {}

  virtual const Counters& counters() const = 0;
  /// Counters of the baseline itself (summary fields), e.g. gated ranges, failed updates.
  virtual std::vector<std::pair<std::string, uint64_t>> Extra() const = 0;
  virtual size_t ParticleCount() const = 0;
  /// Steps the estimator could not complete (undone or skipped, the run goes on), the kind they
  /// are counted under, and what the last one said.
  virtual uint64_t Failures() const = 0;
  virtual const char* FailureKind() const = 0;
  virtual std::string LastFailure() const = 0;

  /// Every beacon ever ranged, by ID (kGathering: no position yet).
  virtual std::vector<BeaconEstimate> Map() const = 0;
  /// The final best path, one pose per accepted odometry step (the start pose first), and the
  /// utime of each.
  virtual std::vector<Pose2> BestPath() const = 0;
  virtual std::vector<int64_t> PathTimes() const = 0;
  virtual Pose2 BestPose() const = 0;
  /// Row-major 3x3, order x y theta.
  virtual std::array<double, 9> PoseCovariance() const = 0;
  virtual RangeCalibration MeanCalibration() const { return RangeCalibration{}; }
};

/// `p` composed with the increment (dx, dy, dtheta) in its own frame.
inline Pose2 ComposeIncrement(const Pose2& p, double dx, double dy, double dtheta) {
  const double c = std::cos(p.theta), s = std::sin(p.theta);
  return Pose2{p.x + c * dx - s * dy, p.y + s * dx + c * dy, p.theta + dtheta};
}

}  // namespace civnav::beacons
