// Range-only FastSLAM of ID'd beacons and the robot path (the paper's section 4).
//
// BeaconSlam runs MRPT's mrpt::bayes::CParticleFilter (standard proposal, systematic resampling
// when the normalised N_eff = 1 / (N sum w^2) falls below resample_beta: eq. 8 with beta = 0.5) on
// civnav's particle set. A particle is a path hypothesis with its own heading bias and range
// calibration, and one 2D Kalman filter per beacon, all held in a shared copy-on-write Store.
// Each odometry increment is one filter step (an action, no observation), so every particle's
// path has one pose per odometry step; each set of ranges is one step with an observation.
// Weights are the paper's equation 7 in log space (mixed with an outlier density: range_model.h).
//
// New beacons are gathered per ID in the odometry frame until Trilaterate() accepts them, then
// seeded in every particle (mapped through the particle's pose); when two mirror hypotheses
// remain, each particle draws one and the weights decide.
//
// Every input is checked before it reaches MRPT: non-finite values, negative or too long ranges,
// odometry jumps are counted in Counters and skipped, never asserted on.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "civnav/beacons/range_model.h"
#include "civnav/beacons/settings.h"
#include "civnav/beacons/store.h"
#include "civnav/beacons/trilateration.h"

namespace civnav::beacons {

/// One range of the robot's radio to a beacon.
struct RangeReading {
  int32_t beacon_id = 0;
  double range_m = 0.0;
};

/// What is known of a beacon: gathering ranges, initialised with two mirror hypotheses that the
/// particles still disagree on, tracked, or converged (largest sigma <= converged_sigma_m).
enum class BeaconState { kGathering, kAmbiguous, kTracking, kConverged };
const char* ToString(BeaconState s);

struct BeaconEstimate {
  int32_t id = 0;
  BeaconState state = BeaconState::kGathering;
  double x = 0.0, y = 0.0;  ///< the best particle's mean (0 while gathering)
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  uint64_t ranges = 0;          ///< ranges accepted for this beacon
  double minority_share = 0.0;  ///< weight of the particles holding the other mirror hypothesis
};

/// Counted rejections and events; every input is accepted or counted once under one kind.
struct Counters {
  uint64_t odometry = 0, ranges = 0;  ///< accepted
  uint64_t nonfinite_odometry = 0, odometry_jump = 0;
  uint64_t nonfinite_range = 0, bad_range = 0, unknown_beacon = 0;
  uint64_t steps = 0, resamplings = 0, beacons_initialised = 0, weight_resets = 0;
  uint64_t outliers = 0;  ///< particle-range pairs judged outliers (not a rejection of input)
  /// Mirror images decided by the odometry-frame samples (particles on the other re-seeded).
  uint64_t mirrors_decided = 0;
  /// Accepted odometry steps whose reported covariance drove the motion noise ([motion]
  /// use_reported_covariance), and those whose covariance was given (not all zero) but invalid
  /// (not finite, not symmetric or not positive semi-definite): the [motion] model was used.
  /// Neither rejects the increment.
  uint64_t odometry_covariance_used = 0, odometry_covariance_invalid = 0;
};

/// A reported odometry covariance (row-major, dx dy dtheta) checked for use as motion noise:
/// finite, symmetric to 1e-9 of its largest diagonal element, positive semi-definite (to the same
/// tolerance). `lower` is a Cholesky factor (row-major lower triangle, L L^T = C; a column whose
/// pivot is zero within the tolerance is zero, so semi-definite covariances factor too).
struct ReportedCovariance {
  bool given = false;  ///< not all zero
  bool valid = false;  ///< given and passed the checks
  std::array<double, 9> lower{};
};
ReportedCovariance CheckReportedCovariance(const std::array<double, 9>& covariance);

class BeaconSlam {
 public:
  /// Throws std::invalid_argument naming the first invalid setting.
  explicit BeaconSlam(const BeaconSlamSettings& settings);
  ~BeaconSlam();
  BeaconSlam(const BeaconSlam&) = delete;
  BeaconSlam& operator=(const BeaconSlam&) = delete;

  /// The robot's start (map frame); before any input. Default (0, 0, 0).
  void SetInitialPose(const Pose2& world_T_robot, int64_t utime);
  /// A beacon known in advance (surveyed, or a saved map), the same in every particle (map frame;
  /// particles that share their maps keep sharing them).
  void AddKnownBeacon(int32_t id, const BeaconHypothesis& b);
  /// A beacon located in the odometry frame by other means: seeded in every particle through the
  /// particle's own pose, as a trilaterated beacon is (chi2 unused).
  void SeedBeacon(int32_t id, const BeaconHypothesis& odometry_frame);

  /// An odometry increment (robot frame at the start of the step) and, optionally, the source's
  /// covariance of it (row-major, dx dy dtheta; all zero: not given). With [motion]
  /// use_reported_covariance and a valid covariance (CheckReportedCovariance), each particle's
  /// increment noise is drawn from that covariance (its full Cholesky factor, so correlations are
  /// kept) plus the floor [motion] reported_floor_scale^2 times the [motion] model's variances
  /// (diagonal); otherwise from the [motion] model. An invalid covariance is counted
  /// (Counters::odometry_covariance_invalid) and the model is used. False when the increment is
  /// rejected.
  bool Odometry(int64_t utime, double dx_m, double dy_m, double dtheta_rad,
                const std::array<double, 9>& covariance = {});
  /// Ranges taken at one instant. Returns how many were used (others counted).
  int Ranges(int64_t utime, const std::vector<RangeReading>& ranges);

  const Counters& counters() const { return counters_; }
  const BeaconSlamSettings& settings() const { return settings_; }
  size_t ParticleCount() const;

  /// The rigid transform (rotation then translation) from the best particle's frame to the
  /// odometry-anchored frame of the outputs. Range-only data cannot observe where the map and path
  /// lie as a whole; in a particle filter map and path drift together once the first beacons are
  /// in (a random walk of the motion noise that no range can see). What ties them to the known
  /// start is the odometry: each trilaterated beacon's seed, fitted in the dead-reckoned frame.
  /// The transform is the weighted least-squares fit of the best particle's beacons to their
  /// seeds (the mirror image the particle holds), each weighted by 1 / (seed variance + the motion
  /// model's variance of the dead-reckoned position at seeding + sigma^2); identity with fewer
  /// than two seeded beacons, [map] anchor_to_odometry = false, or beacons added by
  /// AddKnownBeacon (their frame is the site's). Map(), BestPath(), BestPose() and
  /// PoseCovariance() are in that frame; Map() and BestPath() refit it, the other two use the
  /// last fit (O(beacons), so not at every pose).
  Pose2 Gauge() const;
  /// Every beacon ever ranged or added, by ID, from the highest-weight particle.
  std::vector<BeaconEstimate> Map() const;
  /// The highest-weight particle's path (one pose per odometry step, the initial pose first) and
  /// the utime of each pose.
  std::vector<Pose2> BestPath() const;
  const std::vector<int64_t>& PathTimes() const { return path_utime_; }
  Pose2 BestPose() const;
  /// Weighted covariance (row-major 3x3, order x y theta) of the particles' current poses about
  /// BestPose(), headings wrapped about its heading.
  std::array<double, 9> PoseCovariance() const;
  /// Weighted mean of the particles' range calibration and heading bias.
  RangeCalibration MeanCalibration() const;
  double MeanHeadingBias() const;
  /// The line-of-sight range noise in use: the online estimate ([range] estimate_sigma), or
  /// [range] sigma_m.
  double RangeSigma() const;
  /// Normalised linear weights of the particles (sum 1) and N_eff / N after the last step.
  std::vector<double> Weights() const;
  double LastEss() const { return last_ess_; }
  /// Store nodes reachable from the particles, and allocated in total.
  Store::Counts SharedNodes() const;
  Store::Counts AllocatedNodes() const;

  class Particles;  // the CParticleFilterCapable implementation (slam.cpp)
  struct Track;     // per-ID gathering state (slam.cpp)
  struct Filter;    // MRPT's CParticleFilter with its options (slam.cpp)

 private:
  BeaconSlamSettings settings_;
  Counters counters_;
  std::unique_ptr<Particles> particles_;
  std::unique_ptr<Filter> filter_;
  /// Beacon ID -> dense index: open addressing (linear probing), slots of (id, index + 1).
  std::vector<std::pair<int32_t, uint32_t>> index_of_;
  std::vector<std::unique_ptr<Track>> tracks_;
  Pose2 odom_;  ///< dead-reckoned pose from the raw increments (map frame at start)
  /// The motion model's variance of the dead-reckoned pose from the start (heading; position),
  /// and the distance travelled: the weights of the rigid fit of the path to the odometry.
  double odo_var_theta_ = 0.0, odo_var_xy_ = 0.0, distance_m_ = 0.0;
  bool known_beacons_ = false;  ///< AddKnownBeacon fixed the map's frame: no gauge fit
  mutable Pose2 gauge_;         ///< the last Gauge() (BestPose and PoseCovariance use it)
  std::vector<int64_t> path_utime_;
  double last_ess_ = 1.0;
  /// The normalised linear weights and the best particle, cached: they change only on steps
  /// with an observation (resampling included), which bump weights_epoch_.
  struct WeightCache {
    uint64_t epoch = UINT64_MAX;
    std::vector<double> w;
    size_t best = 0;
  };
  uint64_t weights_epoch_ = 0;
  mutable WeightCache weight_cache_;
  const WeightCache& CachedWeights() const;
  uint32_t shared_token_ = 0;  ///< owner of the nodes AddKnownBeacon writes for every particle

  uint32_t IndexOf(int32_t id, bool create);
  /// Checks `b`, marks the beacon seeded; its index. Throws std::invalid_argument naming `who`.
  uint32_t Seeded(int32_t id, const BeaconHypothesis& b, const char* who);
  void Step(const void* action, const void* observation);
};

}  // namespace civnav::beacons
