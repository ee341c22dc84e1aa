#include "civnav/structured_light/camera.h"

#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace civnav::structured_light {
namespace {

bool AllFinite(std::initializer_list<double> v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

// d(r f(r))/dr as a function of s = r^2.
double RadialSlope(const CameraIntrinsics& k, double s) {
  return 1 + s * (3 * k.k1 + s * (5 * k.k2 + s * 7 * k.k3));
}

// The smallest r > 0 where the radial slope reaches 0, scanning s = r^2 geometrically up to
// r = 100 (89.4 deg off axis) and bisecting the first sign change; +inf when there is none.
double FoldRadius(const CameraIntrinsics& k) {
  double lo = 0;
  for (double s = 1e-8; s <= 1e4; s *= 1.01) {
    if (RadialSlope(k, s) <= 0) {
      double hi = s;
      for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; ++i) {
        const double mid = 0.5 * (lo + hi);
        (RadialSlope(k, mid) <= 0 ? hi : lo) = mid;
      }
      return std::sqrt(lo);
    }
    lo = s;
  }
  return std::numeric_limits<double>::infinity();
}

}  // namespace

const char* ToString(UndistortStatus s) {
  switch (s) {
    case UndistortStatus::kOk:
      return "ok";
    case UndistortStatus::kNoConvergence:
      return "no_convergence";
    case UndistortStatus::kBeyondFold:
      return "beyond_fold";
    case UndistortStatus::kRoundTripError:
      return "round_trip_error";
    case UndistortStatus::kNotFinite:
      return "not_finite";
  }
  return "unknown";
}

bool CameraIntrinsics::IsValid(std::string* error) const {
  std::ostringstream m;
  if (!AllFinite({fx, fy, cx, cy, k1, k2, p1, p2, k3})) {
    m << "camera intrinsics and distortion must be finite";
  } else if (fx <= 0 || fy <= 0) {
    m << "camera focal lengths fx = " << fx << ", fy = " << fy << " must be > 0";
  } else if (width < 0 || height < 0 || (width == 0) != (height == 0)) {
    m << "camera image size " << width << " x " << height
      << " must be both > 0, or 0 x 0 (unknown until the first image)";
  } else {
    return true;
  }
  if (error) *error = m.str();
  return false;
}

Camera::Camera(const CameraIntrinsics& intrinsics) : k_(intrinsics) {
  std::string error;
  if (!k_.IsValid(&error)) throw std::invalid_argument("structured_light::Camera: " + error);
  fold_radius_ = FoldRadius(k_);
}

bool Camera::SetImageSize(int width, int height, std::string* error) {
  if (width <= 0 || height <= 0) {
    if (error)
      *error = "image size " + std::to_string(width) + " x " + std::to_string(height) +
               " must be positive";
    return false;
  }
  if (HasImageSize() && (width != k_.width || height != k_.height)) {
    if (error)
      *error = "image size " + std::to_string(width) + " x " + std::to_string(height) +
               " differs from the camera's " + std::to_string(k_.width) + " x " +
               std::to_string(k_.height);
    return false;
  }
  k_.width = width;
  k_.height = height;
  return true;
}

Eigen::Vector2d Camera::Distort(const Eigen::Vector2d& q, Eigen::Matrix2d* J) const {
  const double x = q.x(), y = q.y();
  const double r2 = x * x + y * y;
  const double f = 1 + r2 * (k_.k1 + r2 * (k_.k2 + r2 * k_.k3));
  const double xd = x * f + 2 * k_.p1 * x * y + k_.p2 * (r2 + 2 * x * x);
  const double yd = y * f + k_.p1 * (r2 + 2 * y * y) + 2 * k_.p2 * x * y;
  if (J) {
    // df/d(r2), then the chain rule with d(r2)/dx = 2x.
    const double df = k_.k1 + r2 * (2 * k_.k2 + r2 * 3 * k_.k3);
    const double dxd_dx = f + 2 * x * x * df + 2 * k_.p1 * y + 6 * k_.p2 * x;
    const double dxd_dy = 2 * x * y * df + 2 * k_.p1 * x + 2 * k_.p2 * y;
    const double dyd_dx = 2 * x * y * df + 2 * k_.p1 * x + 2 * k_.p2 * y;
    const double dyd_dy = f + 2 * y * y * df + 6 * k_.p1 * y + 2 * k_.p2 * x;
    *J << k_.fx * dxd_dx, k_.fx * dxd_dy, k_.fy * dyd_dx, k_.fy * dyd_dy;
  }
  return {k_.fx * xd + k_.cx, k_.fy * yd + k_.cy};
}

std::optional<Eigen::Vector2d> Camera::Undistort(const Eigen::Vector2d& pixel,
                                                 UndistortStatus* status, Eigen::Matrix2d* J,
                                                 const Eigen::Vector2d* start) const {
  auto fail = [&](UndistortStatus s) -> std::optional<Eigen::Vector2d> {
    if (status) *status = s;
    return std::nullopt;
  };
  if (!pixel.allFinite()) return fail(UndistortStatus::kNotFinite);
  Eigen::Vector2d q = start && start->allFinite() ? *start : Unproject(pixel);
  // Start inside the fold radius.
  const double rmax = fold_radius_;
  if (q.norm() >= rmax) q *= 0.5 * rmax / q.norm();
  Eigen::Matrix2d Jd;
  bool converged = false;
  for (int it = 0; it < 100; ++it) {
    const Eigen::Vector2d e = pixel - Distort(q, &Jd);
    if (e.norm() < 1e-9) {
      converged = true;
      break;
    }
    const double det = Jd.determinant();
    if (!(std::abs(det) > 0) || !std::isfinite(det)) break;
    Eigen::Vector2d step = Jd.inverse() * e;
    // Damping: never step to or beyond the fold radius.
    for (int h = 0; h < 60 && (q + step).norm() >= rmax; ++h) step *= 0.5;
    q += step;
    if (step.norm() < 1e-12) {
      converged = (pixel - Distort(q, &Jd)).norm() < kRoundTripTolerancePx;
      break;
    }
  }
  if (!converged || !q.allFinite()) return fail(UndistortStatus::kNoConvergence);
  if (q.norm() >= rmax * (1 - 1e-9) || !(Jd.determinant() > 0))
    return fail(UndistortStatus::kBeyondFold);
  if ((Distort(q, &Jd) - pixel).norm() > kRoundTripTolerancePx)
    return fail(UndistortStatus::kRoundTripError);
  if (J) *J = Jd.inverse();
  if (status) *status = UndistortStatus::kOk;
  return q;
}

Eigen::Vector2d Camera::Project(const Eigen::Vector2d& q) const {
  return {k_.fx * q.x() + k_.cx, k_.fy * q.y() + k_.cy};
}

Eigen::Vector2d Camera::Unproject(const Eigen::Vector2d& p) const {
  return {(p.x() - k_.cx) / k_.fx, (p.y() - k_.cy) / k_.fy};
}

ValidityMask BuildValidityMask(const Camera& camera) {
  if (!camera.HasImageSize())
    throw std::invalid_argument(
        "structured_light::BuildValidityMask: the camera's image size is not known yet "
        "(Camera::SetImageSize from the first image)");
  ValidityMask m;
  m.width = camera.intrinsics().width;
  m.height = camera.intrinsics().height;
  m.valid.assign(static_cast<size_t>(m.width) * m.height, 0);
  for (int v = 0; v < m.height; ++v)
    for (int u = 0; u < m.width; ++u) {
      const bool ok = camera.Undistort(Eigen::Vector2d(u, v)).has_value();
      m.valid[static_cast<size_t>(v) * m.width + u] = ok ? 1 : 0;
      if (!ok) ++m.masked;
    }
  return m;
}

}  // namespace civnav::structured_light
