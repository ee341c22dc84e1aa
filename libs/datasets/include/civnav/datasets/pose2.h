// The planar pose the dataset readers share, and its composition.
#pragma once

namespace civnav::datasets {

/// A planar pose: position (m) and heading (rad, counter-clockwise from +x).
struct Pose2 {
  double x_m = 0;
  double y_m = 0;
  double theta_rad = 0;
};

/// The heading wrapped to (-pi, pi].
double WrapAngle(double a);

/// `a` composed with the increment `d` expressed in `a`'s frame (SE(2)); heading wrapped.
Pose2 Compose(const Pose2& a, const Pose2& d);

/// The increment from `a` to `b`, in `a`'s frame: Compose(a, Between(a, b)) == b.
Pose2 Between(const Pose2& a, const Pose2& b);

}  // namespace civnav::datasets
