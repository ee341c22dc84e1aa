// CARMEN log files (the format of the Radish / Freiburg 2D laser datasets, e.g. the Intel lab):
// the laser records ROBOTLASER1 and FLASER, and the corrected robot poses VERTEX2 that a
// SLAM-corrected log (TORO/graph format merged into it) carries. No LCM: the importer
// (`civnav-import carmen`) and the tests turn these into messages or features.
//
// Records read (whitespace-separated fields, one record a line):
//   ROBOTLASER1 laser_type start_angle field_of_view angular_resolution maximum_range accuracy
//               remission_mode num_readings [range]*num_readings num_remissions
//               [remission]*num_remissions laser_x laser_y laser_theta robot_x robot_y
//               robot_theta tv rv forward_safety side_safety turn_axis timestamp host
//               logger_timestamp
//   FLASER num_readings [range]*num_readings laser_x laser_y laser_theta robot_x robot_y
//          robot_theta timestamp host logger_timestamp
//          (no angles in the record: the SICK convention of CARMEN, a 180 deg field of view from
//          -pi/2; beams pi/(n-1) apart for an odd count n (181, 361: both ends included), pi/n
//          for an even one (180, 360); no maximum range in the record: the reader's
//          `flaser_max_range_m`)
//   VERTEX2 id x y theta    the corrected robot pose of the id-th laser record (0-based, in file
//                           order of the laser records), as in the Intel lab's corrected log
// Every other record (ODOM, PARAM, EDGE2, comments starting with '#', ...) is counted and ignored.
// Laser and robot poses of a record are in the odometry frame; the laser's offset in the robot
// frame is robot^-1 * laser, and its corrected pose is vertex * offset.
//
// Ranges: a beam has a return when its range is finite, > 0 and not above the maximum range (a
// range above it, such as the SICK's 81.83 m no-return code, is no return). The beam angle a is
// counter-clockwise from the sensor's forward axis: a = start_angle + i * angular_resolution.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "civnav/datasets/pose2.h"

namespace civnav::datasets {

/// One laser record.
struct CarmenLaser {
  enum class Kind { kRobotLaser1, kFlaser };
  Kind kind = Kind::kRobotLaser1;
  int line = 0;  ///< 1-based line of the record in the file
  double start_angle_rad = 0;
  double angular_resolution_rad = 0;
  double max_range_m = 0;
  /// The range quantum: 10^-d for the most decimals d printed in the record's ranges (0.01 m for
  /// ranges printed in centimetres); 1 when every range is an integer.
  double range_quantum_m = 1;
  std::vector<double> ranges_m;  ///< as recorded (NaN where the text was not a finite number)
  Pose2 laser;                   ///< laser pose, odometry frame
  Pose2 robot;                   ///< robot pose, odometry frame
  double timestamp_s = 0;        ///< the record's timestamp (seconds since 1970)
  std::string host;
  double logger_timestamp_s = 0;

  double Angle(int beam) const { return start_angle_rad + beam * angular_resolution_rad; }
  /// True for a beam with a return: finite, > 0 and <= max_range_m.
  bool HasReturn(int beam) const;
  int Returns() const;
  /// The laser in the robot frame: robot^-1 * laser.
  Pose2 LaserOffset() const { return Between(robot, laser); }
};

struct CarmenLog {
  std::vector<CarmenLaser> lasers;  ///< every laser record, in file order
  /// vertices[i] is the corrected robot pose of lasers[i] (VERTEX2 with id i); empty when the
  /// log has none. has_vertex[i] is false where the log gave no VERTEX2 of that id.
  std::vector<Pose2> vertices;
  std::vector<bool> has_vertex;
  int64_t robotlaser1 = 0, flaser = 0, vertex2 = 0;
  int64_t other_records = 0;  ///< ignored lines (other record types, comments, blank lines)

  /// The corrected pose of laser record i's laser: vertex * offset. Requires has_vertex[i].
  Pose2 CorrectedLaserPose(size_t i) const;
};

struct CarmenOptions {
  double flaser_max_range_m = 80.0;  ///< FLASER records carry none (> 0)
};

/// Reads a whole CARMEN log. Throws std::runtime_error naming the file and line for a file that
/// cannot be read, a laser or VERTEX2 record that does not parse (a laser record is never skipped:
/// its index is the profile's), or a VERTEX2 id that repeats or is negative, and after reading, a
/// VERTEX2 whose id has no laser record.
CarmenLog ReadCarmenLog(const std::string& path, const CarmenOptions& options = {});

}  // namespace civnav::datasets
