// MRPT's own range-only RBPF (mrpt::slam::CMetricMapBuilderRBPF with a CBeaconMap per particle),
// run in-process as the reference of beacon-slam's [map] mode = rbpf, on the same inputs as the
// other modes and with the settings of an MRPT ini file (e.g. MRPT's
// config_files/rbpf-slam/RO-SLAM_simulatedData_MC.ini, section [MappingApplication] and its
// map sections), seeded like MRPT's rbpf-slam program (RANDOM_SEED: the global MRPT generator,
// randomized after the builder is made).
//
// The inputs reach MRPT as rbpf-slam sees them in a rawlog written by civnav-export: each
// odometry increment one CActionRobotMovement2D (a raw odometry reading, emOdometry, with the
// motion model of civnav/datasets/rawlog.h's writer fitted to its covariance), then one sensory
// frame holding a CObservationBeaconRanges per ranges call up to the next increment; the pair is
// processed (processActionObservation) when the next increment arrives, or at Finish().
//
// Guards: MRPT asserts on non-finite values and on an action without odometry. Every increment
// and range is checked before it reaches MRPT (counted in Counters as BeaconSlam counts them:
// nonfinite_odometry, odometry_jump, nonfinite_range, bad_range), every pair carries an action,
// and every call into MRPT is inside try/catch: an exception is counted (`rbpf_failed_steps`,
// the message kept in LastError()) and the run goes on with the next pair. Beacons whose MRPT
// estimate is not finite are reported as gathering and counted (`rbpf_nonfinite_beacons`: how
// many IDs ever were).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "civnav/beacons/baseline.h"
#include "civnav/beacons/settings.h"
#include "civnav/core/config.h"

namespace civnav::beacons {

struct RbpfSettings {
  std::string mrpt_ini;            ///< [rbpf] mrpt_ini: MRPT's RBPF-SLAM settings
  uint64_t seed = 1;               ///< [particles] seed (--seed): MRPT's RANDOM_SEED
  double max_range_m = 150.0;      ///< [range] max_range_m: a longer range is refused
  double max_step_m = 5.0;         ///< [motion] max_step_m
  double max_step_rad = 1.5;       ///< [motion] max_step_rad
  double converged_sigma_m = 0.5;  ///< [map] converged_sigma_m
};

/// [rbpf] mrpt_ini (required), [particles] seed, [range] max_range_m, [motion] max_step_m and
/// max_step_rad, [map] converged_sigma_m.
RbpfSettings LoadRbpfSettings(const Config& c);

class RbpfReference : public SlamBaseline {
 public:
  /// Reads the MRPT ini; throws std::invalid_argument when it cannot be read or MRPT refuses it.
  explicit RbpfReference(const RbpfSettings& settings);
  ~RbpfReference() override;

  void SetInitialPose(const Pose2& world_T_robot, int64_t utime,
                      const std::array<double, 9>& covariance = {}) override;
  bool Odometry(int64_t utime, double dx_m, double dy_m, double dtheta_rad,
                const std::array<double, 9>& covariance) override;
  int Ranges(int64_t utime, const std::vector<RangeReading>& ranges, double sigma_m) override;
  void Finish() override;

  const Counters& counters() const override { return counters_; }
  std::vector<std::pair<std::string, uint64_t>> Extra() const override;
  size_t ParticleCount() const override;
  uint64_t Failures() const override { return failed_; }
  const char* FailureKind() const override { return "rbpf_failed_step"; }
  std::string LastFailure() const override { return last_error_; }
  std::vector<BeaconEstimate> Map() const override;
  std::vector<Pose2> BestPath() const override;
  std::vector<int64_t> PathTimes() const override { return times_; }
  Pose2 BestPose() const override;
  std::array<double, 9> PoseCovariance() const override;

  uint64_t failed_steps() const { return failed_; }
  const std::string& LastError() const { return last_error_; }

 private:
  struct Impl;
  void ProcessPending();

  RbpfSettings settings_;
  Counters counters_;
  std::unique_ptr<Impl> impl_;
  std::vector<Pose2> odom_;      ///< dead-reckoned pose per accepted step (start pose first)
  std::vector<int64_t> times_;   ///< utime per accepted step
  std::vector<size_t> pf_step_;  ///< per pose of MRPT's particle paths: the step it belongs to
  uint64_t failed_ = 0;
  mutable std::set<int32_t> nonfinite_beacons_;  ///< IDs MRPT ever gave a non-finite estimate
  std::string last_error_;
};

}  // namespace civnav::beacons
