#include "civnav/structured_light/triangulate.h"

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
  auto fail = [&](PointStatus s) -> std::optional<StripePoint> {
    if (status) *status = s;
    return std::nullopt;
  };
  Eigen::Matrix2d dq_dpx;
  const auto q = camera_.Undistort(pixel, nullptr, &dq_dpx, start_ray);
  if (!q) return fail(PointStatus::kUndistortFailed);
  RayStatus rs;
  Eigen::Matrix<double, 3, 2> dX_dq;
  const auto X = plane_.Intersect(*q, &rs, &dX_dq);
  if (!X) return fail(rs == RayStatus::kParallel ? PointStatus::kParallel : PointStatus::kBehind);
  StripePoint p;
  p.pixel = pixel;
  p.ray = *q;
  p.camera = *X;
  p.profile = plane_.ToProfile(*X);
  const Eigen::Vector3d dXp_dv = plane_.rotation() * (dX_dq * dq_dpx.col(1));
  p.resolution_m = Eigen::Vector2d(dXp_dv.x(), dXp_dv.z()).norm();
  if (status) *status = PointStatus::kOk;
  return p;
}

}  // namespace civnav::structured_light
