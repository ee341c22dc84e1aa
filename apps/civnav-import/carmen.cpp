// civnav-import carmen: a CARMEN log (ROBOTLASER1 / FLASER laser records, VERTEX2 corrected
// poses) -> range_profile_t messages and the corrected laser poses as ground truth.
//
//   civnav-import carmen LOG --out URL|PATH [--channel NAME] [--truth-channel NAME]
//                        [--flaser-max-range M]
//
// One range_profile_t per laser record, in file order, none dropped (a record without returns
// gives an empty profile), so that a profile's index in the output is its record's index among
// the laser records. A profile stays in the laser's frame: a beam at angle a (counter-clockwise
// from the sensor's forward axis) of range r is x_m = -r sin(a), z_m = r cos(a); only beams with
// a return are points (a range above the record's maximum range, or not > 0, is no return), each
// with its beam index in `column`, `resolution_m` the record's range quantum (0.01 m for ranges
// printed in centimetres) and quality 1. The i-th VERTEX2 is the corrected robot pose of the i-th
// laser record; composed with the laser's offset from the robot (robot^-1 * laser of the record)
// it goes as pose2d_t (id -1, the laser in the map frame) to the ground-truth channel, never to
// odometry. The reader is civnav/datasets/carmen.h. A record stamped before the previous one (the
// Intel lab log has 97) would be dropped by the runtime: stamps are made strictly increasing
// (MonotonicRestamper, clamp: such a record gets the previous stamp + 1 us) and both counts are
// printed.
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>

#include <civnav/pose2d_t.hpp>
#include <civnav/range_profile_t.hpp>
#include "civnav/datasets/carmen.h"
#include "civnav/datasets/restamp.h"
#include "civnav/features/noise.h"
#include "importer.h"

namespace civnav::import {

namespace {

int RunCarmen(const std::string& path, const std::string& out_target, const std::string& channel,
              const std::string& truth_channel, const datasets::CarmenOptions& options) {
  const datasets::CarmenLog log = datasets::ReadCarmenLog(path, options);
  Output out(out_target);
  datasets::MonotonicRestamper restamper(datasets::RestampPolicy::kClamp, 1);
  int64_t backwards = 0, empty = 0, beams = 0, returns = 0, truths = 0;
  double previous_s = -INFINITY;
  range_profile_t msg{};
  msg.source = "civnav-import:carmen:" + path;
  for (size_t i = 0; i < log.lasers.size(); ++i) {
    const datasets::CarmenLaser& l = log.lasers[i];
    if (l.timestamp_s < 0 || l.timestamp_s > 4e12)
      throw std::runtime_error(path + ":" + std::to_string(l.line) + ": timestamp " +
                               std::to_string(l.timestamp_s) + " is not seconds since 1970");
    if (l.timestamp_s < previous_s) ++backwards;
    previous_s = l.timestamp_s;
    const int64_t utime = restamper.Next(std::llround(l.timestamp_s * 1e6));
    msg.utime = utime;
    msg.points.clear();
    for (int b = 0; b < static_cast<int>(l.ranges_m.size()); ++b) {
      ++beams;
      if (!l.HasReturn(b)) continue;
      const features::ProfilePoint p = features::LidarPoint(l.ranges_m[b], l.Angle(b), b);
      range_point_t q{};
      q.column = b;
      q.x_m = p.x_m;
      q.z_m = p.z_m;
      q.resolution_m = l.range_quantum_m;
      q.quality = 1.0f;
      msg.points.push_back(q);
    }
    returns += static_cast<int64_t>(msg.points.size());
    if (msg.points.empty()) ++empty;
    msg.n_points = static_cast<int32_t>(msg.points.size());
    msg.columns = static_cast<int32_t>(l.ranges_m.size());  // beams examined
    out.Write(channel, msg);
    if (i < log.has_vertex.size() && log.has_vertex[i]) {
      const datasets::Pose2 p = log.CorrectedLaserPose(i);
      pose2d_t t{};
      t.utime = utime;
      t.source = "civnav-import:carmen:corrected-laser-pose";
      t.id = -1;
      t.x_m = p.x_m;
      t.y_m = p.y_m;
      t.theta_rad = p.theta_rad;
      out.Write(truth_channel, t);
      ++truths;
    }
  }
  std::cout << "civnav-import carmen: laser records " << log.lasers.size() << " (ROBOTLASER1 "
            << log.robotlaser1 << ", FLASER " << log.flaser << "), profiles " << log.lasers.size()
            << " (empty " << empty << "), beams " << beams << " (returns " << returns
            << "), ground-truth poses " << truths << " (VERTEX2 " << log.vertex2
            << "), backwards stamps " << backwards << ", restamped " << restamper.restamped()
            << ", other lines " << log.other_records << " -> " << out_target << " (" << channel
            << ", " << truth_channel << ")\n";
  return 0;
}

}  // namespace

int ImportCarmen(const std::vector<std::string>& args) {
  const Args a = ParseArgs(args, {"--out", "--channel", "--truth-channel", "--flaser-max-range"});
  if (a.positional.size() != 1) throw StartupError("carmen takes one LOG");
  if (!a.Has("--out")) throw StartupError("--out is required");
  datasets::CarmenOptions options;
  if (a.Has("--flaser-max-range") &&
      (!ParseReal(a.Get("--flaser-max-range", ""), &options.flaser_max_range_m) ||
       !(options.flaser_max_range_m > 0)))
    throw StartupError("--flaser-max-range '" + a.Get("--flaser-max-range", "") +
                       "' is not a range > 0 in metres");
  const std::string& file = a.positional[0];
  if (!std::ifstream(file))
    throw StartupError("cannot open '" + file + "': " + std::strerror(errno));
  const std::string channel = a.Get("--channel", "CIVNAV_RANGE_PROFILES");
  const std::string truth = a.Get("--truth-channel", "GT_LASER_POSE");
  if (channel.empty() || truth.empty() || channel == truth)
    throw StartupError("--channel and --truth-channel must be two non-empty names");
  { const Output probe(a.Get("--out", "")); }
  return RunCarmen(file, a.Get("--out", ""), channel, truth, options);
}

}  // namespace civnav::import
