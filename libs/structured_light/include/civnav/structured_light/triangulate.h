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
#include <cstdint>
#include <optional>
#include <vector>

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
  // The same from an undistorted ray q of `raw_pixel` and its derivative dq/dv along the image
  // column (e.g. from a ColumnRayTable): the plane intersection, the profile point and r.
  std::optional<StripePoint> FromRay(const Eigen::Vector2d& raw_pixel, const Eigen::Vector2d& ray,
                                     const Eigen::Vector2d& dray_dv,
                                     PointStatus* status = nullptr) const;

 private:
  Camera camera_;
  LaserPlane plane_;
};

// Undistorted rays along each integer image column u, tabled for the fast path's centres (u an
// integer, v sub-pixel): knots every `step` rows, v_k = -1 + step k up to v >= height, holding the
// exact ray q(u, v_k) and dq/dv (Camera::Undistort); between knots q is the cubic Hermite
// interpolant and dq/dv its derivative. Each segment is verified when the table is built at
// three interior rows (v_k + step/4, step/2, 3 step/4) against the forward model: the pixel
// residual |Distort(q) - (u, v)| there must stay below kTolerancePx and dq/dv within
// kSlopeTolerance (relative) of the inverse Distort Jacobian at q. A segment that meets it is
// used as is; one that meets it after one Newton step from the interpolant (checked the same way)
// gets that step at every look-up; any other (a knot that does not undistort, the fold nearby)
// is not tabled, and Ray() returns false so the caller undistorts exactly.
class ColumnRayTable {
 public:
  static constexpr double kTolerancePx = 1e-4;
  // dq/dv against the inverse Distort Jacobian at the check rows, relative.
  static constexpr double kSlopeTolerance = 1e-6;
  ColumnRayTable() = default;
  // Throws std::invalid_argument when the camera's image size is unknown or step < 1.
  explicit ColumnRayTable(const Camera& camera, int step = 8);

  bool empty() const { return knots_.empty(); }
  // The ray of raw pixel (u, v) and dq/dv, u in [0, width), v in [-1, height]; false when u or v
  // is outside or the segment is not tabled.
  bool Ray(int u, double v, Eigen::Vector2d* ray, Eigen::Vector2d* dray_dv) const;

  // Segments per kind (for tests and the docs): as is, with one Newton step, not tabled.
  int64_t plain_segments() const { return plain_; }
  int64_t newton_segments() const { return newton_; }
  int64_t untabled_segments() const { return untabled_; }
  // The largest check value met at the check rows of the tabled segments (after the Newton
  // step where there is one): the pixel residual, or the relative slope error scaled by
  // kTolerancePx / kSlopeTolerance, whichever is larger.
  double max_residual_px() const { return max_residual_px_; }

 private:
  struct Knot {
    double qx, qy, dx, dy;  // q and dq/dv
  };
  enum Kind : uint8_t { kUntabled = 0, kPlain = 1, kNewton = 2 };
  // The interpolant on segment `k` of column u at t in [0, 1].
  void Interpolate(int u, int k, double t, Eigen::Vector2d* q, Eigen::Vector2d* dq) const;

  std::optional<Camera> camera_;  // a copy, for the Newton step
  int width_ = 0, height_ = 0, step_ = 8, knots_per_column_ = 0;
  std::vector<Knot> knots_;    // [u * knots_per_column_ + k]
  std::vector<uint8_t> kind_;  // [u * (knots_per_column_ - 1) + k]
  int64_t plain_ = 0, newton_ = 0, untabled_ = 0;
  double max_residual_px_ = 0;
};

}  // namespace civnav::structured_light
