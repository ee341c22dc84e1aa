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

double NoiseModel::Sigma(const ProfilePoint& p) const {
  double sigma;
  Eigen::Matrix2d c;
  Describe(p, &sigma, &c);
  return sigma;
}

Eigen::Matrix2d NoiseModel::Covariance(const ProfilePoint& p) const {
  double sigma;
  Eigen::Matrix2d c;
  Describe(p, &sigma, &c);
  return c;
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
