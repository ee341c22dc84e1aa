#include "beacons.h"

#include <sstream>
#include <utility>
#include <vector>

#include "importer.h"

namespace civnav::import {

Pose2 ParsePose2(const std::string& text, const std::string& option) {
  std::vector<std::string> parts;
  std::stringstream ss(text);
  std::string p;
  while (std::getline(ss, p, ',')) parts.push_back(p);
  double v[3];
  if (parts.size() != 3 || !ParseReal(parts[0], &v[0]) || !ParseReal(parts[1], &v[1]) ||
      !ParseReal(parts[2], &v[2])) {
    throw StartupError(option + " '" + text + "': expected x,y,theta (three finite numbers)");
  }
  return {v[0], v[1], v[2]};
}

odometry_t MakeOdometry(int64_t utime, const std::string& source, const Pose2& increment,
                        const Pose2& pose_after) {
  odometry_t m{};
  m.utime = utime;
  m.source = source;
  m.dx_m = increment.x_m;
  m.dy_m = increment.y_m;
  m.dtheta_rad = increment.theta_rad;
  m.x_m = pose_after.x_m;
  m.y_m = pose_after.y_m;
  m.theta_rad = pose_after.theta_rad;
  return m;
}

OdometryStream::OdometryStream(std::string source, const Pose2& start,
                               std::optional<sim::OdometryDegradeOptions> degrade)
    : source_(std::move(source)), pose_(start) {
  if (degrade) {
    degrader_.emplace(*degrade);
    source_ += " (odometry degraded, seed " + std::to_string(degrade->seed) + ")";
  }
}

odometry_t OdometryStream::Start(int64_t utime) {
  have_last_ = true;
  last_utime_ = utime;
  return MakeOdometry(utime, source_, {}, pose_);
}

odometry_t OdometryStream::Step(int64_t utime, const Pose2& increment) {
  Pose2 inc = increment;
  if (degrader_) {
    const double dt_s = have_last_ ? 1e-6 * static_cast<double>(utime - last_utime_) : 0.0;
    const sim::OdometryIncrement d =
        degrader_->Degrade({increment.x_m, increment.y_m, increment.theta_rad}, dt_s);
    inc = {d.dx_m, d.dy_m, d.dtheta_rad};
  }
  have_last_ = true;
  last_utime_ = utime;
  pose_ = datasets::Compose(pose_, inc);
  return MakeOdometry(utime, source_, inc, pose_);
}

sim::OdometryDegradeOptions ParseDegradeSeed(const std::string& text) {
  long long seed = 0;
  if (!ParseInt(text, &seed) || seed < 0) {
    throw StartupError("--degrade-odometry '" + text + "': expected a seed (integer >= 0)");
  }
  sim::OdometryDegradeOptions o;
  o.seed = static_cast<uint64_t>(seed);
  return o;
}

pose2d_t MakeTruthPose(int64_t utime, const std::string& source, const Pose2& pose) {
  pose2d_t m{};
  m.utime = utime;
  m.source = source;
  m.id = -1;
  m.x_m = pose.x_m;
  m.y_m = pose.y_m;
  m.theta_rad = pose.theta_rad;
  return m;
}

}  // namespace civnav::import
