// civnav-import rawlog: an MRPT rawlog -> odometry_t, beacon_ranges_t and range_profile_t (the one
// rawlog importer; its reader is civnav/datasets/rawlog.h).
//
//   civnav-import rawlog FILE --out URL|PATH [--ground-truth FILE] [--initial-pose x,y,theta]
//                        [--degrade-odometry SEED]
//
//   CIVNAV_ODOMETRY        odometry_t: the CActionRobotMovement2D increments (mean and covariance
//                          of MRPT's pose change), or, in a rawlog without them, the increments
//                          between consecutive CObservationOdometry poses (covariance zero). The
//                          first message is a zero increment at the start pose, (0, 0, 0) unless
//                          --initial-pose says otherwise: the rawlog's first record when that is a
//                          zero increment, otherwise one added 1 us before the first record.
//   CIVNAV_BEACON_RANGES   beacon_ranges_t, tag_id -1, one per CObservationBeaconRanges, sigma_m
//   its
//                          stdError; a range that is not finite or is negative is skipped and
//                          counted.
//   CIVNAV_RANGE_PROFILES  range_profile_t, one per CObservation2DRangeScan (also when no beam is
//                          valid): beam i at angle a (counter-clockwise from the sensor's forward
//                          axis) and range r becomes x_m = -r sin(a), z_m = r cos(a), column = i,
//                          resolution_m the scan's stdError, quality 1; invalid beams are skipped.
//                          Profiles stay in the sensor's frame.
//   GT_BEACONS             beacon_map_t from --ground-truth (MRPT's `id x y z ...` file), once, at
//                          the start.
// --degrade-odometry SEED: as for plaza (the covariance of a degraded increment is left zero).
// Stamps: MRPT's invalid stamp (0: the RO-SLAM demo's actions) takes the stamp of the record before
// it (the first valid stamp for leading ones), and every stamp that does not increase over the
// previous record's is moved 1 us after it (clamped, over all channels, in file order), so each
// message has its own utime and the log keeps the rawlog's order; the counts are printed.
#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>

#include <civnav/range_profile_t.hpp>
#include "beacons.h"
#include "civnav/datasets/rawlog.h"
#include "civnav/datasets/restamp.h"
#include "civnav/features/noise.h"
#include "importer.h"
#include "ordered.h"

namespace civnav::import {

namespace {

namespace rawlog = civnav::datasets::rawlog;
using rawlog::Kind;

inline const char* const kRangeProfilesChannel = "CIVNAV_RANGE_PROFILES";

bool IsZero(const Pose2& p) { return p.x_m == 0 && p.y_m == 0 && p.theta_rad == 0; }

int RunRawlog(const std::string& path, const std::string& out_target, const std::string& truth_path,
              const Pose2& start, const std::optional<sim::OdometryDegradeOptions>& degrade) {
  rawlog::Contents c = rawlog::Read(path);
  std::vector<datasets::Issue> issues;
  std::vector<rawlog::TruthBeacon> truth;
  if (!truth_path.empty()) {
    try {
      truth = rawlog::ReadBeaconTruth(truth_path, &issues);
    } catch (const std::exception& e) {
      throw StartupError(e.what());
    }
  }
  for (const auto& issue : issues) std::cerr << "civnav-import: " << issue.ToString() << "\n";

  // Which odometry: increments when there are any, else differences of odometry poses.
  bool have_increments = false;
  for (const auto& r : c.records) have_increments |= r.kind == Kind::kOdometryIncrement;
  int64_t unused_odometry = 0;

  // Stamps, in file order, over all records.
  int64_t first_valid = 0;
  size_t leading = 0;
  bool any_valid = false;
  for (const auto& r : c.records) {
    if (r.has_stamp) {
      first_valid = r.utime;
      any_valid = true;
      break;
    }
    ++leading;
  }
  if (!any_valid) first_valid = static_cast<int64_t>(leading);  // no clock at all: 0, 1, 2 ... us
  datasets::MonotonicRestamper clock;
  int64_t invalid_stamps = 0, restamped_valid = 0;
  std::vector<int64_t> utimes(c.records.size());
  for (size_t i = 0; i < c.records.size(); ++i) {
    const auto& r = c.records[i];
    int64_t t = 0;
    if (r.has_stamp) {
      t = r.utime;
    } else {
      ++invalid_stamps;
      t = i < leading ? first_valid - static_cast<int64_t>(leading - i) : utimes[i - 1];
    }
    utimes[i] = clock.Next(t);
    if (r.has_stamp && utimes[i] != r.utime) ++restamped_valid;
  }

  Output out(out_target);
  OrderedOutput ordered;
  const std::string source = "civnav-import:rawlog:" + path.substr(path.find_last_of('/') + 1);
  OdometryStream odometry(source, start, degrade);
  const bool rawlog_has_start = !c.records.empty() &&
                                c.records.front().kind == Kind::kOdometryIncrement &&
                                IsZero(c.records.front().pose);
  const int64_t start_utime =
      c.records.empty() ? 0 : (rawlog_has_start ? utimes.front() : utimes.front() - 1);
  if (!rawlog_has_start) {
    ordered.Add(kOdometryChannel, odometry.Start(start_utime));
  }
  bool have_last_odometry_pose = false;
  Pose2 last_odometry_pose;
  int64_t bad_ranges = 0, offset_ranges = 0, scans = 0, beams_skipped = 0;
  for (size_t i = 0; i < c.records.size(); ++i) {
    const auto& r = c.records[i];
    const int64_t utime = utimes[i];
    switch (r.kind) {
      case Kind::kOdometryIncrement:
      case Kind::kOdometryPose: {
        if ((r.kind == Kind::kOdometryIncrement) != have_increments) {
          ++unused_odometry;
          break;
        }
        Pose2 inc = r.pose;
        if (r.kind == Kind::kOdometryPose) {
          inc = have_last_odometry_pose ? datasets::Between(last_odometry_pose, r.pose) : Pose2{};
          have_last_odometry_pose = true;
          last_odometry_pose = r.pose;
        }
        odometry_t m = odometry.Step(utime, inc);
        if (r.kind == Kind::kOdometryIncrement && !degrade) {
          for (int a = 0; a < 3; ++a) {
            for (int b = 0; b < 3; ++b) m.covariance[a][b] = r.covariance[3 * a + b];
          }
        }
        ordered.Add(kOdometryChannel, m);
        break;
      }
      case Kind::kBeaconRanges: {
        beacon_ranges_t m{};
        m.utime = utime;
        m.source = source;
        m.tag_id = -1;
        for (const auto& br : r.ranges) {
          if (!std::isfinite(br.range_m) || br.range_m < 0) {
            ++bad_ranges;
            continue;
          }
          if (br.sensor_x_m != 0 || br.sensor_y_m != 0 || br.sensor_z_m != 0) ++offset_ranges;
          beacon_range_t x{};
          x.beacon_id = br.beacon_id;
          x.range_m = br.range_m;
          x.sigma_m = std::isfinite(r.sigma_m) && r.sigma_m > 0 ? r.sigma_m : 0;
          m.ranges.push_back(x);
        }
        m.n_ranges = static_cast<int16_t>(m.ranges.size());
        ordered.Add(kBeaconRangesChannel, m);
        break;
      }
      case Kind::kScan: {
        ++scans;
        range_profile_t m{};
        m.utime = utime;
        m.source = r.sensor_label.empty() ? source : r.sensor_label;
        const double resolution = std::isfinite(r.sigma_m) && r.sigma_m > 0 ? r.sigma_m : 0;
        for (const auto& b : r.beams) {
          if (!b.valid || !std::isfinite(b.range_m) || !std::isfinite(b.angle_rad) ||
              b.range_m <= 0) {
            ++beams_skipped;
            continue;
          }
          const features::ProfilePoint q = features::LidarPoint(b.range_m, b.angle_rad, b.index);
          range_point_t p{};
          p.column = b.index;
          p.x_m = q.x_m;
          p.z_m = q.z_m;
          p.resolution_m = resolution;
          p.quality = 1.0f;
          m.points.push_back(p);
        }
        m.n_points = static_cast<int32_t>(m.points.size());
        m.columns = static_cast<int32_t>(r.beams.size());  // beams examined
        ordered.Add(kRangeProfilesChannel, m);
        break;
      }
    }
  }
  if (!truth.empty()) {
    ordered.Add(kTruthBeaconsChannel, MakeTruthMap(start_utime, source, truth));
  }
  ordered.Flush(out);
  if (offset_ranges > 0) {
    std::cerr << "civnav-import: warning: " << offset_ranges
              << " ranges were measured by a radio off the robot's origin; beacon_ranges_t "
                 "does not carry that offset\n";
  }
  std::string ignored;
  for (const auto& [name, n] : c.ignored) ignored += " " + name + " " + std::to_string(n);
  std::cout << "civnav-import rawlog: entries " << c.entries << ", records " << c.records.size()
            << ", restamped " << invalid_stamps + restamped_valid << " (zero stamps "
            << invalid_stamps << ", not increasing " << restamped_valid << ")"
            << ", odometry from "
            << (have_increments ? "CActionRobotMovement2D" : "CObservationOdometry")
            << " (other odometry left out " << unused_odometry << "), bad ranges " << bad_ranges
            << ", scans " << scans << " (beams skipped " << beams_skipped << "), ignored"
            << (ignored.empty() ? std::string(" 0") : ignored) << ", ground-truth beacons "
            << truth.size() << " -> " << out_target << " (" << ordered.CountsText() << ")\n";
  return 0;
}

}  // namespace

int ImportRawlog(const std::vector<std::string>& args) {
  const Args a =
      ParseArgs(args, {"--out", "--ground-truth", "--initial-pose", "--degrade-odometry"});
  if (a.positional.size() != 1) throw StartupError("rawlog takes one FILE");
  if (!a.Has("--out")) throw StartupError("--out is required");
  const std::string& file = a.positional[0];
  if (!std::ifstream(file)) {
    throw StartupError("cannot open '" + file + "': " + std::strerror(errno));
  }
  const std::string truth = a.Get("--ground-truth", "");
  if (!truth.empty() && !std::ifstream(truth)) {
    throw StartupError("cannot open '" + truth + "': " + std::strerror(errno));
  }
  Pose2 start{};
  if (a.Has("--initial-pose")) start = ParsePose2(a.Get("--initial-pose", ""), "--initial-pose");
  { const Output probe(a.Get("--out", "")); }
  std::optional<sim::OdometryDegradeOptions> degrade;
  if (a.Has("--degrade-odometry")) degrade = ParseDegradeSeed(a.Get("--degrade-odometry", ""));
  return RunRawlog(file, a.Get("--out", ""), truth, start, degrade);
}

}  // namespace civnav::import
