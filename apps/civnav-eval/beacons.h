// civnav-eval's beacon scoring (beacons.cpp): used when the truth log carries GT_BEACONS or
// GT_POSE (civnav-sim's beacons stream, civnav-import plaza / rawlog --ground-truth).
#pragma once

#include <string>

namespace civnav::evalapp {

struct BeaconEvalOptions {
  // Truth channels (in the truth log).
  std::string truth_beacons = "GT_BEACONS";  ///< beacon_map_t, the last one is the survey
  std::string truth_pose = "GT_POSE";        ///< pose2d_t, id -1: the robot
  std::string truth_tags = "GT_TAG_POSES";   ///< pose2d_t, id = tag
  // Estimate channels (in the run log).
  std::string beacon_map = "CIVNAV_BEACON_MAP";  ///< beacon_map_t, the last one is scored
  std::string robot_pose = "CIVNAV_ROBOT_POSE";  ///< pose2d_t id -1, covariance x y block
  std::string tag_poses = "CIVNAV_TAG_POSES";    ///< pose2d_t, id = tag
  // Result files scored beside the log's messages ("" = none; --beacons, --path, --tags).
  std::string beacons_csv, path_tum, tags_csv;
  /// A truth sample is matched with the estimate nearest in utime within this (--time-tolerance).
  double tolerance_s = 0.1;
};

/// Does the truth log carry beacon ground truth (truth_beacons or truth_pose)? Throws if it
/// cannot be read.
bool HasBeaconTruth(const std::string& truth_path, const BeaconEvalOptions& o);

/// Scores the beacon map(s), path(s) and tags of the run against the truth and writes report.md,
/// beacon_errors.csv, beacon_summary.csv, path_errors.csv, path_summary.csv, tag_summary.csv,
/// beacons_map.png and path_error.png into `out`. Throws std::runtime_error when there is nothing
/// to score (no estimate of anything the truth has) or a result file does not parse.
int RunBeacons(const std::string& truth_path, const std::string& run_path, const std::string& out,
               const BeaconEvalOptions& o, std::string* summary_line);

}  // namespace civnav::evalapp
