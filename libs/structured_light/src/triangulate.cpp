#include "civnav/structured_light/triangulate.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace civnav::structured_light {

const char* ToString(PointStatus s) {
  switch (s) {
    case PointStatus::kOk:
      return "ok";
    case PointStatus::kUndistortFailed:
      return "undistort_failed";
    case PointStatus::kParallel:
      return "parallel";
    case PointStatus::kBehind:
      return "behind";
  }
  return "unknown";
}

std::optional<StripePoint> Triangulator::Triangulate(const Eigen::Vector2d& pixel,
                                                     PointStatus* status,
                                                     const Eigen::Vector2d* start_ray) const {
  Eigen::Matrix2d dq_dpx;
  const auto q = camera_.Undistort(pixel, nullptr, &dq_dpx, start_ray);
  if (!q) {
    if (status) *status = PointStatus::kUndistortFailed;
    return std::nullopt;
  }
  return FromRay(pixel, *q, dq_dpx.col(1), status);
}

std::optional<StripePoint> Triangulator::FromRay(const Eigen::Vector2d& pixel,
                                                 const Eigen::Vector2d& q,
                                                 const Eigen::Vector2d& dq_dv,
                                                 PointStatus* status) const {
  // LaserPlane::Intersect's rule, with dX/dv = t (w - ray (n.w) / (n.ray)), w = (dq/dv, 0),
  // formed directly instead of through the 3x2 dX/dq.
  const Eigen::Vector3d ray(q.x(), q.y(), 1.0);
  const Eigen::Vector3d& n = plane_.normal();
  const double nr = n.dot(ray);
  if (!(std::abs(nr) >= 1e-12 * ray.norm())) {
    if (status) *status = PointStatus::kParallel;
    return std::nullopt;
  }
  const double t = -plane_.offset() / nr;
  if (!(t > 0)) {
    if (status) *status = PointStatus::kBehind;
    return std::nullopt;
  }
  const Eigen::Vector3d w(dq_dv.x(), dq_dv.y(), 0.0);
  const Eigen::Vector3d dX_dv = t * (w - ray * (n.dot(w) / nr));
  StripePoint p;
  p.pixel = pixel;
  p.ray = q;
  p.camera = t * ray;
  p.profile = plane_.ToProfile(p.camera);
  const Eigen::Matrix3d& R = plane_.rotation();
  // sqrt(a^2 + b^2), not std::hypot (correctly rounded in glibc, several times slower): within
  // an ulp or two, and metres per pixel neither overflow nor underflow a double here.
  const double ra = R.row(0).dot(dX_dv), rb = R.row(2).dot(dX_dv);
  p.resolution_m = std::sqrt(ra * ra + rb * rb);
  if (status) *status = PointStatus::kOk;
  return p;
}

ColumnRayTable::ColumnRayTable(const Camera& camera, int step) : camera_(camera), step_(step) {
  if (!camera.HasImageSize())
    throw std::invalid_argument(
        "structured_light::ColumnRayTable: the camera's image size is "
        "not known yet");
  if (step < 1) throw std::invalid_argument("structured_light::ColumnRayTable: step < 1");
  width_ = camera.intrinsics().width;
  height_ = camera.intrinsics().height;
  // Knots v_k = -1 + step k, k = 0 .. K - 1, the last at or beyond `height`.
  knots_per_column_ = (height_ + 1 + step - 1) / step + 1;
  const int K = knots_per_column_;
  const double nan = std::nan("");
  knots_.assign(static_cast<size_t>(width_) * K, Knot{nan, nan, nan, nan});
  kind_.assign(static_cast<size_t>(width_) * (K - 1), kUntabled);
  for (int u = 0; u < width_; ++u) {
    Eigen::Vector2d prev(nan, nan);
    for (int k = 0; k < K; ++k) {
      Eigen::Matrix2d J;
      const Eigen::Vector2d px(u, -1.0 + step * k);
      const auto q = camera.Undistort(px, nullptr, &J, prev.allFinite() ? &prev : nullptr);
      if (!q) {
        prev.setConstant(nan);
        continue;
      }
      prev = *q;
      knots_[static_cast<size_t>(u) * K + k] = Knot{q->x(), q->y(), J(0, 1), J(1, 1)};
    }
    for (int k = 0; k + 1 < K; ++k) {
      const Knot& a = knots_[static_cast<size_t>(u) * K + k];
      const Knot& b = knots_[static_cast<size_t>(u) * K + k + 1];
      uint8_t& kind = kind_[static_cast<size_t>(u) * (K - 1) + k];
      if (!std::isfinite(a.qx) || !std::isfinite(b.qx)) {
        ++untabled_;
        continue;
      }
      double plain = 0, newton = 0;
      for (const double t : {0.25, 0.5, 0.75}) {
        const Eigen::Vector2d px(u, -1.0 + step * (k + t));
        Eigen::Vector2d q, dq;
        Interpolate(u, k, t, &q, &dq);
        if (!(q.norm() < camera.fold_radius())) {
          plain = newton = INFINITY;
          break;
        }
        // The residual, and dq/dv against the inverse Jacobian at the ray (relative, scaled
        // to pixels so that one tolerance serves both): plain, and after one Newton step.
        Eigen::Matrix2d Jd, J1;
        const Eigen::Vector2d e = px - camera.Distort(q, &Jd);
        const Eigen::Matrix2d Ji = Jd.inverse();
        auto slope_error = [&](const Eigen::Vector2d& d, const Eigen::Vector2d& exact) {
          return (d - exact).norm() / exact.norm() * (kTolerancePx / kSlopeTolerance);
        };
        plain = std::max({plain, e.norm(), slope_error(dq, Ji.col(1))});
        const Eigen::Vector2d q1 = q + Ji * e;
        const Eigen::Vector2d e1 = camera.Distort(q1, &J1) - px;
        newton = std::max({newton, e1.norm(), slope_error(Ji.col(1), J1.inverse().col(1))});
      }
      if (plain <= kTolerancePx) {
        kind = kPlain;
        ++plain_;
        max_residual_px_ = std::max(max_residual_px_, plain);
      } else if (newton <= kTolerancePx) {
        kind = kNewton;
        ++newton_;
        max_residual_px_ = std::max(max_residual_px_, newton);
      } else {
        ++untabled_;
      }
    }
  }
}

void ColumnRayTable::Interpolate(int u, int k, double t, Eigen::Vector2d* q,
                                 Eigen::Vector2d* dq) const {
  const Knot& a = knots_[static_cast<size_t>(u) * knots_per_column_ + k];
  const Knot& b = knots_[static_cast<size_t>(u) * knots_per_column_ + k + 1];
  const double S = step_, t2 = t * t, t3 = t2 * t;
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = (t3 - 2 * t2 + t) * S, h01 = -2 * t3 + 3 * t2,
               h11 = (t3 - t2) * S;
  *q = Eigen::Vector2d(h00 * a.qx + h10 * a.dx + h01 * b.qx + h11 * b.dx,
                       h00 * a.qy + h10 * a.dy + h01 * b.qy + h11 * b.dy);
  // d/dv = (d/dt) / S.
  const double g00 = (6 * t2 - 6 * t) / S, g10 = 3 * t2 - 4 * t + 1, g01 = (-6 * t2 + 6 * t) / S,
               g11 = 3 * t2 - 2 * t;
  *dq = Eigen::Vector2d(g00 * a.qx + g10 * a.dx + g01 * b.qx + g11 * b.dx,
                        g00 * a.qy + g10 * a.dy + g01 * b.qy + g11 * b.dy);
}

bool ColumnRayTable::Ray(int u, double v, Eigen::Vector2d* ray, Eigen::Vector2d* dray_dv) const {
  if (knots_.empty() || u < 0 || u >= width_ || !(v >= -1 && v <= height_)) return false;
  const double s = (v + 1) / step_;
  const int k = std::min(static_cast<int>(s), knots_per_column_ - 2);
  const uint8_t kind = kind_[static_cast<size_t>(u) * (knots_per_column_ - 1) + k];
  if (kind == kUntabled) return false;
  Interpolate(u, k, s - k, ray, dray_dv);
  if (kind == kNewton) {
    Eigen::Matrix2d Jd;
    const Eigen::Vector2d px(u, v);
    const Eigen::Vector2d e = px - camera_->Distort(*ray, &Jd);
    const Eigen::Matrix2d Ji = Jd.inverse();
    *ray += Ji * e;
    *dray_dv = Ji.col(1);
  }
  return true;
}

}  // namespace civnav::structured_light
