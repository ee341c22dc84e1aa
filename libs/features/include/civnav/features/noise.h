// Range-profile points and their noise, the input of the corner extractor (docs/corners.md).
//
// Frame: the profile frame, x_p lateral, z_p forward (metres). Points come ordered by column
// (structured light: the image column; lidar: the beam index), strictly increasing.
//
// Noise models, each giving a point's 2x2 covariance in (x_p, z_p) order:
//   structured light  sigma = sigma_px * r(k) along the camera ray, the unit vector from the
//                     camera centre c (a parameter, in the profile frame) to the point. The
//                     profile frame's origin is the foot of the perpendicular from the camera
//                     centre to the laser plane (structured_light/laser.h), so c = (0, 0) by
//                     default: the ray is taken as its projection into the plane.
//   lidar             sigma_r = a + b * range along the beam, plus quantisation q/sqrt(12)
//                     (variances add), and optionally sigma_angle * range across it. A beam at
//                     angle a (counter-clockwise from forward) of range r is x_p = -r sin(a),
//                     z_p = r cos(a); the sensor is at the origin.
// A variance floor of (1e-3 sigma)^2 across the ray keeps every covariance invertible.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace civnav::features {

/// One point of a range profile.
struct ProfilePoint {
  double x_m = 0;           ///< x_p, lateral
  double z_m = 0;           ///< z_p, forward
  int column = 0;           ///< image column or beam index; strictly increasing along a profile
  double resolution_m = 0;  ///< r(k): metres per pixel of stripe shift (structured light only)
  bool valid = true;        ///< false: no return / no stripe in this column (the point is ignored)
};

/// The lidar beam convention: x_p = -r sin(a), z_p = r cos(a), a counter-clockwise from forward.
ProfilePoint LidarPoint(double range_m, double angle_rad, int beam);

struct NoiseModel {
  enum class Kind { kStructuredLight, kLidar };
  Kind kind = Kind::kLidar;
  // Structured light.
  double sigma_px = 0.1;                                      ///< stripe noise, pixels
  Eigen::Vector2d camera_centre_m = Eigen::Vector2d::Zero();  ///< ray origin in the profile frame
  // Lidar.
  double a_m = 0.01;             ///< range noise at zero range
  double b = 0.0;                ///< range noise per metre of range
  double quantisation_m = 0.0;   ///< range quantum q (contributes q / sqrt(12)); 0: none
  double sigma_angle_rad = 0.0;  ///< beam angle noise (across the beam); 0: none

  static NoiseModel StructuredLight(double sigma_px, const Eigen::Vector2d& camera_centre_m);
  static NoiseModel Lidar(double a_m, double b, double quantisation_m, double sigma_angle_rad = 0);

  /// Where rays start: the camera centre (structured light) or the origin (lidar).
  Eigen::Vector2d Origin() const;
  /// The point's standard deviation along its ray (metres): sigma(k) of the split threshold.
  double Sigma(const ProfilePoint& p) const;
  /// The point's 2x2 covariance in (x_p, z_p).
  Eigen::Matrix2d Covariance(const ProfilePoint& p) const;
  /// Sigma, covariance and distance from Origin() of n points at once, in structure-of-arrays
  /// form (the extractor's per-point pass; the loops vectorise): `resolution` is r(k) (read for
  /// structured light only), the covariance's three distinct entries go to c_xx, c_xz, c_zz.
  void DescribeAll(size_t n, const double* x, const double* z, const double* resolution,
                   double* range, double* sigma, double* c_xx, double* c_xz, double* c_zz) const;

  /// False with a message naming the field, its value and the violated constraint.
  bool IsValid(std::string* error) const;
};

}  // namespace civnav::features
