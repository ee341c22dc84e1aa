// What the beacon importers (plaza, rawlog) share: the default channels beacon-slam reads and the
// GT_* channels nothing but civnav-eval reads, and the messages they write.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>

#include <civnav/beacon_map_t.hpp>
#include <civnav/beacon_ranges_t.hpp>
#include <civnav/odometry_t.hpp>
#include <civnav/pose2d_t.hpp>
#include "civnav/datasets/pose2.h"
#include "civnav/sim/odometry_degrade.h"

namespace civnav::import {

// Inputs of beacon-slam.
inline const char* const kOdometryChannel = "CIVNAV_ODOMETRY";           // odometry_t
inline const char* const kBeaconRangesChannel = "CIVNAV_BEACON_RANGES";  // beacon_ranges_t
// Ground truth, for civnav-eval only (beacon-slam never reads GT_*).
inline const char* const kTruthPoseChannel = "GT_POSE";        // pose2d_t, id -1: the robot
inline const char* const kTruthBeaconsChannel = "GT_BEACONS";  // beacon_map_t, the survey

using datasets::Pose2;

/// Parses "x,y,theta" (metres, radians); throws StartupError naming `option`.
Pose2 ParsePose2(const std::string& text, const std::string& option);

/// An odometry message: increment (dx, dy, dtheta) in the robot frame at the step's start, and
/// the odometry pose after it.
odometry_t MakeOdometry(int64_t utime, const std::string& source, const Pose2& increment,
                        const Pose2& pose_after);

/// The odometry messages of an importer: the poses composed from the start pose, and, with
/// `--degrade-odometry SEED`, each increment degraded first by civnav::sim::OdometryDegrader (the
/// one degradation model, docs/beacons.md), so that every importer degrades the same way.
class OdometryStream {
 public:
  OdometryStream(std::string source, const Pose2& start,
                 std::optional<sim::OdometryDegradeOptions> degrade);

  /// The zero increment at the start pose.
  odometry_t Start(int64_t utime);
  /// The next increment (covariance zero: the caller fills it when it has one).
  odometry_t Step(int64_t utime, const Pose2& increment);

 private:
  std::string source_;
  Pose2 pose_;
  std::optional<sim::OdometryDegrader> degrader_;
  bool have_last_ = false;
  int64_t last_utime_ = 0;
};

/// The value of `--degrade-odometry SEED` (a non-negative integer) as options; throws
/// StartupError naming the option.
sim::OdometryDegradeOptions ParseDegradeSeed(const std::string& text);

/// The robot's ground-truth pose (pose2d_t id -1, covariance zero: not given).
pose2d_t MakeTruthPose(int64_t utime, const std::string& source, const Pose2& pose);

template <class T, class = void>
struct HasZ : std::false_type {};
template <class T>
struct HasZ<T, std::void_t<decltype(std::declval<T>().z_m)>> : std::true_type {};

/// A beacon map (covariance zero: a survey) from any beacons with `id`, `x_m`, `y_m` and
/// optionally `z_m`.
template <class Beacons>
beacon_map_t MakeTruthMap(int64_t utime, const std::string& source, const Beacons& beacons) {
  beacon_map_t map{};
  map.utime = utime;
  map.source = source;
  for (const auto& b : beacons) {
    beacon_t bt{};
    bt.id = b.id;
    bt.x_m = b.x_m;
    bt.y_m = b.y_m;
    if constexpr (HasZ<decltype(b)>::value) bt.z_m = b.z_m;
    map.beacons.push_back(bt);
  }
  map.n_beacons = static_cast<int32_t>(map.beacons.size());
  return map;
}

}  // namespace civnav::import
