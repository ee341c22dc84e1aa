#include "beacons.h"

#include <sstream>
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
