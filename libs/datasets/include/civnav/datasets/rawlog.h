// Reader and writer of MRPT rawlogs (`.rawlog`, gzip-compressed or not), through mrpt::obs and
// mrpt::io, for what civnav uses of them: robot odometry (CActionRobotMovement2D increments or
// CObservationOdometry poses), ranges to ID'd beacons (CObservationBeaconRanges) and 2D laser
// scans (CObservation2DRangeScan). Both rawlog forms are read: action/sensory-frame pairs and
// observation-only logs. Other actions and observations are counted by MRPT class name and left
// out. Stamps are kept as recorded (MRPT's invalid stamp, 0, is reported as `has_stamp = false`):
// restamping is the caller's policy.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "civnav/datasets/pose2.h"
#include "civnav/datasets/text_table.h"

namespace civnav::datasets::rawlog {

enum class Kind {
  kOdometryIncrement,  ///< CActionRobotMovement2D: `pose` is the increment, in the robot frame
  kOdometryPose,       ///< CObservationOdometry: `pose` is the (cumulative) odometry pose
  kBeaconRanges,       ///< CObservationBeaconRanges: `ranges`
  kScan,               ///< CObservation2DRangeScan: `beams`
};

struct BeaconRange {
  int32_t beacon_id = 0;
  double range_m = 0;
  /// Where the ranging radio sits on the robot (MRPT's sensorLocationOnRobot).
  double sensor_x_m = 0, sensor_y_m = 0, sensor_z_m = 0;
};

/// One beam of a scan: `angle_rad` counter-clockwise from the sensor's forward axis.
struct Beam {
  int32_t index = 0;
  double angle_rad = 0;
  double range_m = 0;
  bool valid = false;
};

struct Record {
  Kind kind = Kind::kOdometryIncrement;
  int64_t entry = 0;       ///< 0-based index of the rawlog entry (action collection,
                           ///< sensory frame or observation) it came from
  bool has_stamp = false;  ///< false: MRPT's invalid stamp (0)
  int64_t utime = 0;       ///< microseconds since the Unix epoch, when has_stamp
  std::string sensor_label;

  // kOdometryIncrement / kOdometryPose.
  Pose2 pose;
  /// Covariance of the increment, row-major, order dx dy dtheta (kOdometryIncrement: the mean
  /// and covariance of MRPT's pose change PDF; all zero when it has none).
  std::array<double, 9> covariance{};

  // kBeaconRanges.
  std::vector<BeaconRange> ranges;
  double sigma_m = 0;  ///< the observation's stdError (ranges and scans)
  double min_range_m = 0, max_range_m = 0;

  // kScan: every beam, valid or not, in index order; `max_range_m` and `sigma_m` as above.
  std::vector<Beam> beams;
};

struct Contents {
  std::vector<Record> records;             ///< in file order
  int64_t entries = 0;                     ///< rawlog entries read
  std::map<std::string, int64_t> ignored;  ///< MRPT class name -> how many were left out
};

/// Reads a whole rawlog. Throws std::runtime_error naming the file (and the entry) when it
/// cannot be opened or an entry cannot be deserialised.
Contents Read(const std::string& path);

/// A beacon of MRPT's ground-truth files (RO-SLAM_demo_ground_truth.txt: `id x y z` and further
/// columns, which are ignored).
struct TruthBeacon {
  int id = 0;
  double x_m = 0, y_m = 0, z_m = 0;
};

/// Reads such a file; lines that do not parse (or repeat an id) go to `issues`. Throws
/// std::runtime_error when it cannot be read.
std::vector<TruthBeacon> ReadBeaconTruth(const std::string& path, std::vector<Issue>* issues);

/// An MRPT time stamp (100 ns ticks since 1601) as a utime, and back; exact to 1 us.
int64_t MrptTicksToUtime(int64_t ticks);
int64_t UtimeToMrptTicks(int64_t utime);

/// MRPT's Gaussian odometry motion model with a1..a4 = 0 fitted to an increment's covariance
/// (row-major, dx dy dtheta), as Writer stores it: *min_std_phi = sqrt(C_phiphi), *min_std_xy from
/// the trace of the x-y block. False (nothing set) when the covariance is all zero (not given).
bool FitGaussianOdometryModel(const Pose2& increment, const std::array<double, 9>& covariance,
                              double* min_std_xy, double* min_std_phi);

/// Writes an action/sensory-frame rawlog (gzip-compressed when the name ends in ".gz", plain
/// otherwise, as MRPT's tools read both): each odometry increment becomes a
/// CActionRobotMovement2D in its own action collection, followed by a sensory frame with the
/// observations added after it (possibly none). Every increment is a raw odometry reading
/// (estimation method emOdometry, the one rbpf-slam treats as odometry; MRPT stores the reading
/// and its motion model, and recomputes the Gaussian when it reads the file): with a covariance,
/// MRPT's Gaussian motion model fitted to it (a1..a4 = 0, minStdPHI = sqrt(C_phiphi), minStdXY
/// from the trace of the x-y block; exact for covariances of that model's form, as MRPT's own
/// logs have, to float precision: other cross-correlations are not kept); with a covariance all
/// zero (not given), MRPT's default Gaussian motion model, the uncertainty MRPT's own tools give a
/// plain odometry reading. Observations added before the first increment get a zero
/// increment stamped like the first of them. Throws std::runtime_error on I/O errors.
class Writer {
 public:
  explicit Writer(const std::string& path);
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  void AddOdometry(int64_t utime, const Pose2& increment, const std::array<double, 9>& covariance);
  /// Ranges of one radio at one time; `sigma_m` becomes stdError, the sensor at the robot's
  /// origin unless the ranges say otherwise.
  void AddBeaconRanges(int64_t utime, const std::vector<BeaconRange>& ranges, double sigma_m,
                       const std::string& sensor_label);
  /// Writes what is pending and closes the file.
  void Close();

  int64_t entries_written() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace civnav::datasets::rawlog
