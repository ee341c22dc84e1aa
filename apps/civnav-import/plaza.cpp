// civnav-import plaza: a CMU range-only data set folder (Plaza 1, ...) -> odometry_t,
// beacon_ranges_t, and the ground truth on GT_* channels.
//
//   civnav-import plaza FOLDER --out URL|PATH [--initial-pose x,y,theta] [--degrade-odometry SEED]
//
// The reader is civnav/datasets/plaza.h. Messages (utime = round(t * 1e6) on the data set's clock,
// no offset), written in time order:
//   CIVNAV_ODOMETRY       odometry_t: first a zero increment at the start pose (stamped at the
//                         first ground-truth time when that is earlier than the first step,
//                         otherwise 1 us before the first step), then one per *_DR.txt line, the
//                         translation at the mid-step heading; the pose starts at --initial-pose,
//                         else the first ground-truth pose, else (0, 0, 0). Covariance zero (the
//                         data set gives none).
//   CIVNAV_BEACON_RANGES  beacon_ranges_t, tag_id -1: the *_TD.txt lines of the robot's radio
//                         (the most frequent sender), consecutive lines of one time in one
//                         message; sigma_m 0 (not given). Ranges from other senders are skipped
//                         and counted.
//   GT_POSE               pose2d_t id -1: every *_GT.txt line.
//   GT_BEACONS            beacon_map_t: the *_TL.txt survey (z 0), once, at the start utime.
// --degrade-odometry SEED degrades the odometry (only it) by the seeded model of
// civnav/sim/odometry_degrade.h (docs/beacons.md).
// A line that does not parse is reported as FILE:LINE and skipped. Lines out of time order (Plaza
// 1's *_TD.txt has two blocks of ranges, 217 lines, filed after later ones) are put in time order
// and counted: their own stamps are kept. A stamp that repeats within a channel after that is
// restamped (1 us later) and counted.
#include <algorithm>
#include <iostream>
#include <map>

#include "beacons.h"
#include "civnav/datasets/plaza.h"
#include "civnav/datasets/restamp.h"
#include "importer.h"
#include "ordered.h"

namespace civnav::import {

namespace {

namespace plaza = civnav::datasets::plaza;
using civnav::datasets::MonotonicRestamper;

// Sorts records by time (stable) and returns how many were filed before an earlier one.
template <class T>
int64_t SortByTime(std::vector<T>* records) {
  int64_t late = 0;
  double latest = -1;
  for (const auto& r : *records) {
    if (r.t_s < latest) ++late;
    latest = std::max(latest, r.t_s);
  }
  std::stable_sort(records->begin(), records->end(),
                   [](const T& a, const T& b) { return a.t_s < b.t_s; });
  return late;
}

int RunPlaza(const std::string& folder, const std::string& out_target, const Pose2* initial_pose,
             const std::optional<sim::OdometryDegradeOptions>& degrade) {
  plaza::Dataset d;
  try {
    d = plaza::ReadFolder(folder);
  } catch (const std::exception& e) {
    throw StartupError(e.what());
  }
  for (const auto& issue : d.issues) std::cerr << "civnav-import: " << issue.ToString() << "\n";
  if (d.odometry.empty()) throw StartupError(d.odometry_file + ": no odometry line parsed");
  const int64_t reordered =
      SortByTime(&d.odometry) + SortByTime(&d.ranges) + SortByTime(&d.ground_truth);
  Output out(out_target);
  OrderedOutput ordered;
  const std::string source = "civnav-import:plaza:" + d.name;

  // Start pose and its stamp.
  Pose2 start{};
  if (initial_pose) {
    start = *initial_pose;
  } else if (!d.ground_truth.empty()) {
    start = d.ground_truth.front().pose;
  }
  const int64_t first_step = plaza::SecondsToUtime(d.odometry.front().t_s);
  int64_t start_utime = first_step - 1;
  if (!d.ground_truth.empty()) {
    start_utime = std::min(start_utime, plaza::SecondsToUtime(d.ground_truth.front().t_s));
  }

  int64_t restamped = 0;
  {
    MonotonicRestamper clock;
    OdometryStream odometry(source, start, degrade);
    ordered.Add(kOdometryChannel, odometry.Start(clock.Next(start_utime)));
    for (const auto& step : d.odometry) {
      ordered.Add(kOdometryChannel, odometry.Step(clock.Next(plaza::SecondsToUtime(step.t_s)),
                                                  plaza::StepIncrement(step)));
    }
    restamped += clock.restamped();
  }

  // The robot's radio: the most frequent sender.
  std::map<int, int64_t> per_sender;
  for (const auto& r : d.ranges) ++per_sender[r.sender_id];
  int robot_radio = 0;
  int64_t most = -1;
  for (const auto& [id, n] : per_sender) {
    if (n > most) most = n, robot_radio = id;
  }
  int64_t other_sender = 0;
  {
    MonotonicRestamper clock;
    beacon_ranges_t msg{};
    bool open = false;
    int64_t open_utime = 0;
    auto flush = [&]() {
      if (!open) return;
      msg.utime = clock.Next(open_utime);
      msg.n_ranges = static_cast<int16_t>(msg.ranges.size());
      ordered.Add(kBeaconRangesChannel, msg);
      open = false;
    };
    for (const auto& r : d.ranges) {
      if (r.sender_id != robot_radio) {
        ++other_sender;
        continue;
      }
      const int64_t utime = plaza::SecondsToUtime(r.t_s);
      if (open && (utime != open_utime || msg.ranges.size() >= 1000)) flush();
      if (!open) {
        msg = beacon_ranges_t{};
        msg.source = source;
        msg.tag_id = -1;
        open = true;
        open_utime = utime;
      }
      beacon_range_t br{};
      br.beacon_id = r.beacon_id;
      br.range_m = r.range_m;
      br.sigma_m = 0;
      msg.ranges.push_back(br);
    }
    flush();
    restamped += clock.restamped();
  }

  if (!d.ground_truth.empty()) {
    MonotonicRestamper clock;
    for (const auto& gt : d.ground_truth) {
      ordered.Add(kTruthPoseChannel,
                  MakeTruthPose(clock.Next(plaza::SecondsToUtime(gt.t_s)), source, gt.pose));
    }
    restamped += clock.restamped();
  }
  if (!d.survey.empty()) {
    ordered.Add(kTruthBeaconsChannel, MakeTruthMap(start_utime, source, d.survey));
  }
  ordered.Flush(out);
  std::cout << "civnav-import plaza: " << d.name << ": odometry steps " << d.odometry.size()
            << ", ranges " << d.ranges.size() << " (robot radio " << robot_radio
            << ", other senders skipped " << other_sender << "), ground truth "
            << d.ground_truth.size() << ", surveyed beacons " << d.survey.size()
            << ", skipped lines " << d.issues.size() << ", reordered " << reordered
            << ", restamped " << restamped << " -> " << out_target << " (" << ordered.CountsText()
            << ")\n";
  return 0;
}

}  // namespace

int ImportPlaza(const std::vector<std::string>& args) {
  const Args a = ParseArgs(args, {"--out", "--initial-pose", "--degrade-odometry"});
  if (a.positional.size() != 1) throw StartupError("plaza takes one FOLDER");
  if (!a.Has("--out")) throw StartupError("--out is required");
  Pose2 initial{};
  const bool have_initial = a.Has("--initial-pose");
  if (have_initial) initial = ParsePose2(a.Get("--initial-pose", ""), "--initial-pose");
  std::optional<sim::OdometryDegradeOptions> degrade;
  if (a.Has("--degrade-odometry")) degrade = ParseDegradeSeed(a.Get("--degrade-odometry", ""));
  return RunPlaza(a.positional[0], a.Get("--out", ""), have_initial ? &initial : nullptr, degrade);
}

}  // namespace civnav::import
