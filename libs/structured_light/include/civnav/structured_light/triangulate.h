// From a raw stripe pixel to a point on the laser plane, with its range resolution r.
//
//   raw pixel (u, v) --Camera::Undistort--> ray q = (x, y) --LaserPlane::Intersect--> X_c
//   --LaserPlane::ToProfile--> X_p = (x_p, y_p = 0, z_p)
//
// Range resolution r: the in-plane length of the profile point's move when the stripe moves one
// pixel along its image column (v -> v + 1 at fixed u), to first order, in metres per pixel:
//   r = |d(x_p, z_p)/dv| = |R dX_c/dq  dq/d(u, v)  (0, 1)^T|
// with dq/d(u, v) the inverse of the distortion Jacobian at the undistorted ray (Camera) and
// dX_c/dq = t (I - q~ n^T/(n.q~)) [e_x e_y], q~ = (x, y, 1), t = -d/(n.q~) (LaserPlane). It grows
// with range roughly as range^2 (docs/stripe.md, the paper's Figure 3).
#pragma once

#include <Eigen/Core>
#include <optional>

#include "civnav/structured_light/camera.h"
#include "civnav/structured_light/laser.h"

namespace civnav::structured_light {

// Why a pixel gives no point.
enum class PointStatus { kOk = 0, kUndistortFailed, kParallel, kBehind };
const char* ToString(PointStatus s);

struct StripePoint {
  Eigen::Vector2d pixel;    // raw (u, v)
  Eigen::Vector2d ray;      // undistorted normalised (x, y)
  Eigen::Vector3d camera;   // X_c, metres
  Eigen::Vector3d profile;  // X_p, metres (y_p = 0 up to rounding)
  double resolution_m = 0;  // r, metres per pixel of stripe shift along v
};

class Triangulator {
 public:
  Triangulator(Camera camera, LaserPlane plane)
      : camera_(std::move(camera)), plane_(std::move(plane)) {}

  const Camera& camera() const { return camera_; }
  Camera& camera() { return camera_; }
  const LaserPlane& plane() const { return plane_; }

  // The point of a raw pixel, or nullopt with the reason in `status`.
  // `start_ray`, when given, starts the undistortion there (Camera::Undistort).
  std::optional<StripePoint> Triangulate(const Eigen::Vector2d& raw_pixel,
                                         PointStatus* status = nullptr,
                                         const Eigen::Vector2d* start_ray = nullptr) const;

 private:
  Camera camera_;
  LaserPlane plane_;
};

}  // namespace civnav::structured_light
