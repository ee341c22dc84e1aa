// Reader of the CMU range-only data sets ("Navigating with Ranging Radios", Djugash, Hamner and
// Roth 2009: Plaza 1, Plaza 2, ...) in the text form GTSAM redistributes: one folder with
//   NAME_DR.txt  odometry increments  `time[s] step_distance[m] heading_change[rad]`
//   NAME_TD.txt  ranges               `time[s] sender_id beacon_id range[m]`
//   NAME_GT.txt  ground-truth path    `time[s] x[m] y[m] heading[rad]`   (optional)
//   NAME_TL.txt  beacon survey        `beacon_id x[m] y[m]`              (optional)
// Fields are separated by blanks or tabs; blank lines and lines starting with `#` are skipped; a
// line that does not parse is recorded as an issue (file, line, reason) and skipped. Times stay on
// the data set's own clock (seconds); `SecondsToUtime` is the one conversion to utime.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "civnav/datasets/pose2.h"
#include "civnav/datasets/text_table.h"

namespace civnav::datasets::plaza {

/// One odometry increment: the robot moved `distance_m` while its heading changed by `dtheta_rad`.
struct OdometryStep {
  double t_s = 0;
  double distance_m = 0;
  double dtheta_rad = 0;
};

/// One range from radio `sender_id` (the robot's, in Plaza 1 always 2) to beacon `beacon_id`.
struct Range {
  double t_s = 0;
  int sender_id = 0;
  int beacon_id = 0;
  double range_m = 0;
};

/// A planar pose in the data set's (ground-truth) frame.
using Pose = Pose2;
using datasets::Compose;

struct StampedPose {
  double t_s = 0;
  Pose pose;
};

/// A surveyed beacon position (the survey is planar: no height).
struct SurveyedBeacon {
  int id = 0;
  double x_m = 0;
  double y_m = 0;
};

using datasets::Issue;

struct Dataset {
  std::string name;    ///< the files' common prefix, e.g. "Plaza1"
  std::string folder;  ///< as given
  std::string odometry_file, ranges_file, ground_truth_file, survey_file;  ///< "" when absent
  std::vector<OdometryStep> odometry;                                      ///< file order
  std::vector<Range> ranges;                                               ///< file order
  std::vector<StampedPose> ground_truth;  ///< empty when there is no *_GT.txt
  std::vector<SurveyedBeacon> survey;     ///< empty when there is no *_TL.txt
  std::vector<Issue> issues;              ///< every skipped line

  bool has_ground_truth() const { return !ground_truth_file.empty(); }
  bool has_survey() const { return !survey_file.empty(); }
};

/// Reads a data set folder. Throws std::runtime_error naming the folder or file when the folder
/// cannot be read, when it holds no (or more than one) *_DR.txt or *_TD.txt, or when a file that
/// exists cannot be opened. Lines that do not parse do not throw: they are listed in `issues`.
Dataset ReadFolder(const std::string& folder);

/// Parsers of single files (ReadFolder's parts), appending skipped lines to `issues`.
std::vector<OdometryStep> ReadOdometry(const std::string& path, std::vector<Issue>* issues);
std::vector<Range> ReadRanges(const std::string& path, std::vector<Issue>* issues);
std::vector<StampedPose> ReadGroundTruth(const std::string& path, std::vector<Issue>* issues);
std::vector<SurveyedBeacon> ReadSurvey(const std::string& path, std::vector<Issue>* issues);

/// utime of a data set time: round(t * 1e6), on the data set's clock, no offset.
int64_t SecondsToUtime(double t_s);

/// The increment of one step in the robot frame at its start, integrated with the translation at
/// the mid-step heading: (d cos(dtheta/2), d sin(dtheta/2), dtheta). Composing these increments
/// gives x += d cos(theta + dtheta/2), y += d sin(theta + dtheta/2), theta += dtheta.
Pose StepIncrement(const OdometryStep& step);

/// The odometry path from `start`: element 0 is `start`, element k+1 the pose after step k.
std::vector<Pose> IntegrateOdometry(const Pose& start, const std::vector<OdometryStep>& steps);

}  // namespace civnav::datasets::plaza
