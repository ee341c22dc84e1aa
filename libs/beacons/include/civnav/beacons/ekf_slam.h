// EKF-SLAM of a few ranging beacons and the robot (the paper's alternative to FastSLAM; the
// baseline of beacon-slam's [map] mode = ekf).
//
// One Gaussian over the robot pose (x, y, theta), the range calibration (scale, bias) and every
// initialised beacon's (x, y): the state [x y theta scale bias b1x b1y b2x b2y ...] with its full
// covariance. Odometry increments predict the pose with the motion noise of BeaconSlamSettings
// (sigma_xy per axis, sigma_theta; [motion] of the shared config); each range is one scalar update
// of z = scale * sqrt(dx^2 + dy^2 + dz^2) + bias + N(0, sigma^2) ([range] dz_m, sigma_m), after a
// chi-square gate on the innovation: a range with nu^2 / S above `gate_chi2` is an outlier, counted
// and not used. The calibration is a state ([calibration] mode != none: priors and per-update
// random walks of [calibration]; none: scale 1, bias 0 with zero variance). New beacons are
// trilaterated from the ranges gathered in the odometry frame exactly as BeaconSlam gathers them
// ([init], Trilaterate of trilateration.h); a beacon is added to the state only once the
// trilateration is unique (an EKF holds one hypothesis: a mirror-ambiguous beacon keeps
// gathering), mapped through the current pose with the pose's uncertainty and the fit's.
//
// Guards: non-finite or too long odometry and non-finite, negative or too long ranges are counted
// in Counters as BeaconSlam counts them; an update whose result is not finite or leaves a negative
// variance is undone and counted (`failed_updates`); nothing non-finite is ever returned.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "civnav/beacons/baseline.h"
#include "civnav/beacons/settings.h"
#include "civnav/core/config.h"

namespace civnav::beacons {

struct EkfSlamSettings {
  BeaconSlamSettings shared;  ///< motion, range, calibration, init, map keys of beacon_slam.ini
  double gate_chi2 = 9.0;     ///< [ekf] gate_chi2: nu^2 / S above this is an outlier (1 dof)
  /// [ekf] max_beacons: the state grows by two per beacon (the covariance quadratically).
  int max_beacons = 200;

  bool IsValid(std::string* error) const;
};

/// The shared sections (LoadBeaconSlamSettings) and [ekf] gate_chi2, max_beacons.
EkfSlamSettings LoadEkfSlamSettings(const Config& c);

class EkfSlam : public SlamBaseline {
 public:
  /// Throws std::invalid_argument naming the first invalid setting.
  explicit EkfSlam(const EkfSlamSettings& settings);
  ~EkfSlam() override;

  void SetInitialPose(const Pose2& world_T_robot, int64_t utime,
                      const std::array<double, 9>& covariance = {}) override;
  bool Odometry(int64_t utime, double dx_m, double dy_m, double dtheta_rad,
                const std::array<double, 9>& covariance = {}) override;
  int Ranges(int64_t utime, const std::vector<RangeReading>& ranges, double sigma_m = 0) override;

  const Counters& counters() const override { return counters_; }
  std::vector<std::pair<std::string, uint64_t>> Extra() const override;
  size_t ParticleCount() const override { return 1; }
  uint64_t Failures() const override { return failed_; }
  const char* FailureKind() const override { return "ekf_failed_update"; }
  std::string LastFailure() const override { return last_failure_; }
  std::vector<BeaconEstimate> Map() const override;
  std::vector<Pose2> BestPath() const override { return path_; }
  std::vector<int64_t> PathTimes() const override { return times_; }
  Pose2 BestPose() const override;
  std::array<double, 9> PoseCovariance() const override;
  RangeCalibration MeanCalibration() const override;

  uint64_t gated() const { return gated_; }
  uint64_t failed_updates() const { return failed_; }
  /// The state size (5 + 2 per initialised beacon) and its covariance (row-major), for tests.
  size_t StateSize() const { return x_.size(); }
  const std::vector<double>& Covariance() const { return P_; }

 private:
  struct Track;

  /// One scalar range update of the beacon at state index k; false when gated or failed.
  bool Update(size_t k, double z, double sigma);
  /// Adds a trilaterated beacon (odometry frame) to the state.
  bool Initialise(Track& t, const BeaconHypothesis& h);
  double& P(size_t i, size_t j) { return P_[i * x_.size() + j]; }
  double P(size_t i, size_t j) const { return P_[i * x_.size() + j]; }

  EkfSlamSettings settings_;
  Counters counters_;
  std::vector<double> x_, P_;
  std::vector<double> backup_x_, backup_P_, pht_;  // reused
  Pose2 odom_;  ///< dead-reckoned pose from the raw increments (map frame at start)
  std::map<int32_t, std::unique_ptr<Track>> tracks_;
  std::vector<Pose2> path_;
  std::vector<int64_t> times_;
  uint64_t gated_ = 0, failed_ = 0;
  std::string last_failure_;
};

}  // namespace civnav::beacons
