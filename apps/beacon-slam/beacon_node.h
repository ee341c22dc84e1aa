// beacon-slam's node: odometry_t and beacon_ranges_t in; pose2d_t (robot and tags) and
// beacon_map_t out, and the result files.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include <civnav/beacon_ranges_t.hpp>
#include <civnav/odometry_t.hpp>

#include "civnav/beacons/align.h"
#include "civnav/beacons/baseline.h"
#include "civnav/beacons/slam.h"
#include "civnav/beacons/tags.h"
#include "civnav/eval/planar.h"
#include "civnav/runtime/program.h"

namespace civnav::apps {

// Feeds civnav::beacons::BeaconSlam. The first accepted odometry message sets the start pose
// (its integrated pose x_m, y_m, theta_rad: the importers and the simulator send a zero increment
// there); each later one is one filter step. Rejected (Context::Reject, by kind): ranges before
// the first odometry (`before_odometry`), a message older than the last one of the other input
// channel (`out_of_order`), an odometry increment the filter refuses (`odometry_jump`,
// `nonfinite_odometry`), a range message none of whose ranges could be used for a reason below.
// Counted (Context::Count): each range refused by the filter (`unknown_beacon`, `bad_range`,
// `nonfinite_range`), each odometry gap longer than [odometry] max_gap_s (`odometry_gap`; the
// increment is still used).
//
// [map] mode: `slam` (FastSLAM; [survey] beacons, when given, tie the final map and path to the
// site by a rigid SE(2) fit), `localize` (the beacons of [map] file and [survey] fixed, the robot
// localized only) or `toa` (the conventional baseline: the robot by trilateration on those
// beacons, no filter), and the SLAM baselines on the same inputs and outputs: `ekf` (EKF-SLAM,
// civnav::beacons::EkfSlam; [ekf] keys) and `rbpf` (MRPT's CMetricMapBuilderRBPF in-process,
// civnav::beacons::RbpfReference; [rbpf] mrpt_ini). Their own counters become summary fields; each
// step they could not complete is counted (`ekf_failed_update`, `rbpf_failed_step`) and the run
// goes on.
//
// Tags (tag_id != -1): a particle filter per tag (civnav::beacons::TagTracker) on the live map,
// its estimate published on `tags` with the wall-clock latency from the message's arrival; every
// tag message is kept and, at the end, re-run on the finished (aligned) map for tags.csv. Tag
// input the filter cannot use is counted (`tag_unknown_beacon`, `tag_bad_range`,
// `tag_nonfinite_range`; `tag_no_map` while no beacon is placed) or rejected (`tag_out_of_order`,
// `tag_no_usable_range`).
class BeaconSlamNode : public runtime::Node {
 public:
  BeaconSlamNode(const Config& config, const runtime::Options& options);
  void Start(runtime::Context& ctx) override;
  void Finish(runtime::Context& ctx) override;

  enum class Mode { kSlam, kLocalize, kToa, kEkf, kRbpf };

 private:
  struct TagEpoch {
    int64_t utime;
    int32_t tag;
    std::vector<beacons::TagRange> ranges;
  };
  struct ToaRange {
    int64_t utime;
    int32_t beacon;
    double range_m, odom_x, odom_y;
  };
  struct Results {
    std::vector<beacons::BeaconEstimate> map;
    std::vector<beacons::Pose2> path;
    std::vector<int64_t> times;
    std::vector<beacons::TagEstimate> tags_pf, tags_toa;
  };

  void OnOdometry(runtime::Context& ctx, const odometry_t& msg);
  void OnRanges(runtime::Context& ctx, const beacon_ranges_t& msg);
  void OnTagRanges(runtime::Context& ctx, const beacon_ranges_t& msg);
  void OnToaRanges(runtime::Context& ctx, const beacon_ranges_t& msg);
  bool InOrder(runtime::Context& ctx, int64_t utime, const char* what);
  void PublishMap(runtime::Context& ctx, int64_t utime);
  void PublishPose(runtime::Context& ctx, int64_t utime, const beacons::Pose2& p,
                   const std::array<double, 9>& c);
  /// The placed beacons of the current map (slam, localize) or the known ones (toa).
  std::vector<beacons::KnownBeacon> CurrentMap() const;
  beacons::RangeCalibration CurrentCalibration() const;
  /// The SLAM estimator's counters and map: the baseline's when one runs, else BeaconSlam's.
  const beacons::Counters& Counts() const;
  std::vector<beacons::BeaconEstimate> MapNow() const;
  /// slam, ekf, rbpf: the map is built (not given).
  bool Mapping() const;
  /// Each new failure of the baseline, counted under its kind with its message.
  void CountFailures(runtime::Context& ctx, int64_t utime);
  void WriteResults(const Results& r) const;

  Mode mode_ = Mode::kSlam;
  beacons::BeaconSlam slam_;
  std::unique_ptr<beacons::SlamBaseline> baseline_;  // mode ekf or rbpf
  uint64_t failures_ = 0;                            // of the baseline, counted so far
  runtime::Options options_;
  int64_t max_gap_us_ = 0;
  bool started_ = false;
  int64_t last_odometry_utime_ = 0;
  int64_t last_utime_ = 0;     // of the last message used, either channel
  double filter_cpu_s_ = 0.0;  // thread CPU time inside the filter's calls
  std::string source_;
  std::vector<beacons::RangeReading> readings_;  // reused

  std::vector<beacons::KnownBeacon> known_;  // [map] file + [survey] (localize, toa)
  std::vector<std::pair<int32_t, std::pair<double, double>>> survey_;
  beacons::TagFilterSettings tag_settings_;
  std::unique_ptr<beacons::TagTracker> live_tags_;
  uint64_t live_map_version_ = UINT64_MAX;
  std::vector<TagEpoch> tag_epochs_;
  std::vector<double> tag_latency_ms_;
  std::vector<eval::PlanarEstimate> truth_poses_;  // [channels] truth_pose: path_error.png only
  uint64_t tag_published_ = 0;
  double tag_publish_max_sigma_m_ = 2.0;  // [tags] publish_max_sigma_m: live tags only

  // The ToA baseline (mode toa).
  double toa_window_s_ = 0.0;
  beacons::TrilaterationOptions toa_options_;
  beacons::Pose2 odom_pose_;
  std::deque<ToaRange> toa_window_;
  std::vector<beacons::Pose2> toa_path_;
  std::vector<int64_t> toa_times_;
  uint64_t toa_failed_ = 0;
};

}  // namespace civnav::apps
