#include "civnav/features/noise.h"

#include <cmath>
#include <sstream>

namespace civnav::features {

ProfilePoint LidarPoint(double range_m, double angle_rad, int beam) {
  ProfilePoint p;
  p.x_m = -range_m * std::sin(angle_rad);
  p.z_m = range_m * std::cos(angle_rad);
  p.column = beam;
  return p;
}

NoiseModel NoiseModel::StructuredLight(double sigma_px, const Eigen::Vector2d& camera_centre_m) {
  NoiseModel m;
  m.kind = Kind::kStructuredLight;
  m.sigma_px = sigma_px;
  m.camera_centre_m = camera_centre_m;
  return m;
}

NoiseModel NoiseModel::Lidar(double a_m, double b, double quantisation_m, double sigma_angle_rad) {
  NoiseModel m;
  m.kind = Kind::kLidar;
  m.a_m = a_m;
  m.b = b;
  m.quantisation_m = quantisation_m;
  m.sigma_angle_rad = sigma_angle_rad;
  return m;
}

Eigen::Vector2d NoiseModel::Origin() const {
  return kind == Kind::kStructuredLight ? camera_centre_m : Eigen::Vector2d::Zero();
}

namespace {

// The covariance along^2 u u^T + across^2 v v^T, u = ray / range ((0, 1) at range 0),
// v = (-u_z, u_x), as (xx, xz, zz).
struct Cov3 {
  double xx, xz, zz;
};
inline Cov3 RayCovariance(double rx, double rz, double r, double along, double across) {
  const bool ok = r > 0;
  const double ux = ok ? rx / r : 0.0, uz = ok ? rz / r : 1.0;
  const double a2 = along * along, c2 = across * across;
  return {a2 * ux * ux + c2 * uz * uz, (a2 - c2) * ux * uz, a2 * uz * uz + c2 * ux * ux};
}

}  // namespace

// Along the ray sigma(k); across it 1e-3 sigma(k) (lidar: at least sigma_angle * range). Two
// loops without branches inside (one per kind); with the arrays declared unaliased, the square
// roots and divisions are packed.
void NoiseModel::DescribeAll(size_t n, const double* __restrict x, const double* __restrict z,
                             const double* __restrict resolution, double* __restrict range,
                             double* __restrict sigma, double* __restrict c_xx,
                             double* __restrict c_xz, double* __restrict c_zz) const {
  if (kind == Kind::kStructuredLight) {
    const double ox = camera_centre_m.x(), oz = camera_centre_m.y(), px = sigma_px;
    for (size_t i = 0; i < n; ++i) {
      const double rx = x[i] - ox, rz = z[i] - oz;
      const double r = std::sqrt(rx * rx + rz * rz);
      const double along = px * resolution[i];
      const Cov3 c = RayCovariance(rx, rz, r, along, 1e-3 * along);
      c_xx[i] = c.xx;
      c_xz[i] = c.xz;
      c_zz[i] = c.zz;
      range[i] = r;
      sigma[i] = along;
    }
  } else {
    const double a = a_m, bb = b, q2 = quantisation_m * quantisation_m / 12.0;
    const double angle = sigma_angle_rad;
    const bool jitter = angle > 0;
    for (size_t i = 0; i < n; ++i) {
      const double rx = x[i] - 0.0, rz = z[i] - 0.0;
      const double r = std::sqrt(rx * rx + rz * rz);
      const double s = a + bb * r;
      const double along = std::sqrt(s * s + q2);
      const double across = jitter ? std::max(1e-3 * along, angle * r) : 1e-3 * along;
      const Cov3 c = RayCovariance(rx, rz, r, along, across);
      c_xx[i] = c.xx;
      c_xz[i] = c.xz;
      c_zz[i] = c.zz;
      range[i] = r;
      sigma[i] = along;
    }
  }
}

double NoiseModel::Sigma(const ProfilePoint& p) const {
  double r, sigma, c[3];
  DescribeAll(1, &p.x_m, &p.z_m, &p.resolution_m, &r, &sigma, &c[0], &c[1], &c[2]);
  return sigma;
}

Eigen::Matrix2d NoiseModel::Covariance(const ProfilePoint& p) const {
  double r, sigma, c[3];
  DescribeAll(1, &p.x_m, &p.z_m, &p.resolution_m, &r, &sigma, &c[0], &c[1], &c[2]);
  Eigen::Matrix2d m;
  m << c[0], c[1], c[1], c[2];
  return m;
}

bool NoiseModel::IsValid(std::string* error) const {
  std::ostringstream m;
  if (kind != Kind::kStructuredLight && kind != Kind::kLidar) {
    m << "NoiseModel::kind = " << static_cast<int>(kind) << " is not a known kind";
  } else if (kind == Kind::kStructuredLight && !(std::isfinite(sigma_px) && sigma_px > 0)) {
    m << "NoiseModel::sigma_px = " << sigma_px << ", must be finite and > 0";
  } else if (kind == Kind::kStructuredLight && !camera_centre_m.allFinite()) {
    m << "NoiseModel::camera_centre_m is not finite";
  } else if (kind == Kind::kLidar && !(std::isfinite(a_m) && a_m >= 0)) {
    m << "NoiseModel::a_m = " << a_m << ", must be finite and >= 0";
  } else if (kind == Kind::kLidar && !(std::isfinite(b) && b >= 0)) {
    m << "NoiseModel::b = " << b << ", must be finite and >= 0";
  } else if (kind == Kind::kLidar && !(std::isfinite(quantisation_m) && quantisation_m >= 0)) {
    m << "NoiseModel::quantisation_m = " << quantisation_m << ", must be finite and >= 0";
  } else if (kind == Kind::kLidar && !(std::isfinite(sigma_angle_rad) && sigma_angle_rad >= 0)) {
    m << "NoiseModel::sigma_angle_rad = " << sigma_angle_rad << ", must be finite and >= 0";
  } else if (kind == Kind::kLidar && a_m == 0 && b == 0 && quantisation_m == 0) {
    m << "NoiseModel: a_m, b and quantisation_m are all 0 (a lidar without noise)";
  } else {
    return true;
  }
  if (error) *error = m.str();
  return false;
}

}  // namespace civnav::features
