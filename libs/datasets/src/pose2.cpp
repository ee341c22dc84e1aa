#include "civnav/datasets/pose2.h"

#include <cmath>

namespace civnav::datasets {

double WrapAngle(double a) {
  constexpr double kPi = 3.14159265358979323846;
  a = std::remainder(a, 2 * kPi);  // [-pi, pi]
  return a <= -kPi ? a + 2 * kPi : a;
}

Pose2 Compose(const Pose2& a, const Pose2& d) {
  const double c = std::cos(a.theta_rad);
  const double s = std::sin(a.theta_rad);
  return {a.x_m + c * d.x_m - s * d.y_m, a.y_m + s * d.x_m + c * d.y_m,
          WrapAngle(a.theta_rad + d.theta_rad)};
}

Pose2 Between(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.theta_rad);
  const double s = std::sin(a.theta_rad);
  const double dx = b.x_m - a.x_m;
  const double dy = b.y_m - a.y_m;
  return {c * dx + s * dy, -s * dx + c * dy, WrapAngle(b.theta_rad - a.theta_rad)};
}

}  // namespace civnav::datasets
