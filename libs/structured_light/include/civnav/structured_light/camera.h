// The camera model of the structured-light (line-laser) sensor: OpenCV's pinhole with Brown
// distortion (k1 k2 p1 p2 [k3]), the "plumb_bob" model.
//
// Conventions: camera frame x right, y down, z forward; pixel (u, v) = (column, row) with pixel
// centres at integer coordinates ((0, 0) is the centre of the top-left pixel), as OpenCV has it.
// A normalised ray is q = (x, y) = (X/Z, Y/Z); distortion maps it to a pixel:
//   r^2 = x^2 + y^2,  f(r) = 1 + k1 r^2 + k2 r^4 + k3 r^6
//   x_d = x f + 2 p1 x y + p2 (r^2 + 2 x^2),   y_d = y f + p1 (r^2 + 2 y^2) + 2 p2 x y
//   u = fx x_d + cx,   v = fy y_d + cy          (no skew)
//
// Folding. The model stops being invertible where the radial map r -> r f(r) stops growing, i.e.
// at the smallest r > 0 with d(r f(r))/dr = 1 + 3 k1 r^2 + 5 k2 r^4 + 7 k3 r^6 <= 0 (the fold
// radius; infinite when there is none). Rays beyond it, and pixels whose undistortion does not
// converge to a ray inside it or does not round-trip within the tolerance, are invalid: a
// per-pixel validity mask marks them, the caller counts them and never makes a point from them.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace civnav::structured_light {

struct CameraIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;          // pixels
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;  // Brown, OpenCV order
  int width = 0, height = 0;                      // pixels; 0 x 0: unknown until the first image

  bool HasImageSize() const { return width > 0 && height > 0; }
  // fx, fy > 0, everything finite, the size either 0 x 0 or both > 0.
  bool IsValid(std::string* error) const;
};

// Why a pixel has no ray.
enum class UndistortStatus {
  kOk = 0,
  kNoConvergence,   // the iteration did not converge (the pixel lies beyond the folded region)
  kBeyondFold,      // it converged to a ray at or beyond the fold radius
  kRoundTripError,  // distorting the ray again misses the pixel by more than the tolerance
  kNotFinite,       // the pixel was NaN/Inf
};
const char* ToString(UndistortStatus s);

class Camera {
 public:
  // Throws std::invalid_argument with IsValid's message.
  explicit Camera(const CameraIntrinsics& intrinsics);

  const CameraIntrinsics& intrinsics() const { return k_; }
  // The fold radius in normalised units (+inf when the model never folds).
  double fold_radius() const { return fold_radius_; }

  // The image size when known. SetImageSize is the explicit way to learn it from the first image:
  // it sets an unknown size, accepts the same size again, and refuses (false, `error` says why)
  // a different one or a non-positive one. It invalidates a mask built before.
  bool HasImageSize() const { return k_.HasImageSize(); }
  bool SetImageSize(int width, int height, std::string* error);

  // Ray -> raw pixel (the forward model above). J, when given, is d(u, v)/d(x, y).
  Eigen::Vector2d Distort(const Eigen::Vector2d& ray, Eigen::Matrix2d* J = nullptr) const;

  // Raw pixel -> normalised ray by Newton's method on Distort (damped so that it stays inside the
  // fold radius), converged when the step is below 1e-12 and the pixel residual below
  // `tolerance_px`. J, when given, is d(x, y)/d(u, v) at the solution (the inverse of Distort's).
  // `start`, when given, is where the iteration starts instead of the undistorted-free guess K^-1
  // pixel (e.g. the ray of a neighbouring pixel: fewer iterations, the same ray within the
  // tolerance).
  std::optional<Eigen::Vector2d> Undistort(const Eigen::Vector2d& pixel,
                                           UndistortStatus* status = nullptr,
                                           Eigen::Matrix2d* J = nullptr,
                                           const Eigen::Vector2d* start = nullptr) const;

  // The pixel a ray would have without distortion (K applied to the ray), and its inverse.
  Eigen::Vector2d Project(const Eigen::Vector2d& ray) const;
  Eigen::Vector2d Unproject(const Eigen::Vector2d& ideal_pixel) const;

  static constexpr double kRoundTripTolerancePx = 1e-3;

 private:
  CameraIntrinsics k_;
  double fold_radius_;
};

// One byte per pixel, row-major: 1 where the pixel undistorts to a valid ray, 0 where not.
struct ValidityMask {
  int width = 0, height = 0;
  std::vector<uint8_t> valid;
  int64_t masked = 0;  // pixels with valid == 0
  bool at(int u, int v) const { return valid[static_cast<size_t>(v) * width + u] != 0; }
};

// Throws std::invalid_argument when the camera's image size is not known yet.
ValidityMask BuildValidityMask(const Camera& camera);

}  // namespace civnav::structured_light
