// beacon-slam's node: odometry_t and beacon_ranges_t in; pose2d_t and beacon_map_t out, and the
// result files.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <civnav/beacon_ranges_t.hpp>
#include <civnav/odometry_t.hpp>

#include "civnav/beacons/slam.h"
#include "civnav/runtime/program.h"

namespace civnav::apps {

// Feeds civnav::beacons::BeaconSlam. The first accepted odometry message sets the start pose
// (its integrated pose x_m, y_m, theta_rad: the importers and the simulator send a zero increment
// there); each later one is one filter step. Rejected (Context::Reject, by kind): ranges before
// the first odometry (`before_odometry`), a message older than the last one of the other input
// channel (`out_of_order`), an odometry increment the filter refuses (`odometry_jump`,
// `nonfinite_odometry`), a range message none of whose ranges could be used for a reason below.
// Counted (Context::Count): each range refused by the filter (`unknown_beacon`, `bad_range`,
// `nonfinite_range`), each tag range (`tag_range`), each odometry gap longer than
// [odometry] max_gap_s (`odometry_gap`; the increment is still used).
class BeaconSlamNode : public runtime::Node {
 public:
  BeaconSlamNode(const Config& config, const runtime::Options& options);
  void Start(runtime::Context& ctx) override;
  void Finish(runtime::Context& ctx) override;

 private:
  void OnOdometry(runtime::Context& ctx, const odometry_t& msg);
  void OnRanges(runtime::Context& ctx, const beacon_ranges_t& msg);
  bool InOrder(runtime::Context& ctx, int64_t utime, const char* what);
  void PublishMap(runtime::Context& ctx, int64_t utime);
  void WriteResults() const;

  beacons::BeaconSlam slam_;
  runtime::Options options_;
  int64_t max_gap_us_ = 0;
  bool started_ = false;
  int64_t last_odometry_utime_ = 0;
  int64_t last_utime_ = 0;     // of the last message used, either channel
  double filter_cpu_s_ = 0.0;  // thread CPU time inside the filter's calls
  std::string source_;
  std::vector<beacons::RangeReading> readings_;  // reused
};

}  // namespace civnav::apps
