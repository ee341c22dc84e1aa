#include "civnav/runtime/validate.h"

#include <cmath>
#include <cstddef>

namespace civnav::runtime {
namespace {

// Collects the first problem found; later checks are skipped once one is recorded.
class Checker {
 public:
  void Finite(double v, const char* field) {
    if (ok() && !std::isfinite(v)) reason_ = std::string("nan: ") + field + " is not finite";
  }
  template <size_t N>
  void Finite(const double (&v)[N], const char* field) {
    for (size_t i = 0; i < N; ++i) Finite(v[i], field);
  }
  template <size_t R, size_t C>
  void Finite(const double (&v)[R][C], const char* field) {
    for (size_t i = 0; i < R; ++i) Finite(v[i], field);
  }
  template <class Vec>
  void Length(long n, const Vec& v, const char* field) {
    if (ok() && (n < 0 || static_cast<size_t>(n) != v.size()))
      reason_ = std::string("size: ") + field + " length field " + std::to_string(n) +
                " does not match " + std::to_string(v.size()) + " elements";
  }
  void Require(bool cond, const std::string& what) {
    if (ok() && !cond) reason_ = "value: " + what;
  }
  // Microseconds since 1970 below 2^62 (year ~148,000): sums of utimes and windows never overflow.
  void Utime(int64_t utime) {
    Require(utime >= 0 && utime < (int64_t{1} << 62),
            "utime " + std::to_string(utime) + " is outside [0, 2^62)");
  }
  bool ok() const { return reason_.empty(); }
  std::string reason() const { return reason_; }

 private:
  std::string reason_;
};

}  // namespace

std::string RejectionKind(const std::string& reason) {
  const auto colon = reason.find(':');
  return colon == std::string::npos ? reason : reason.substr(0, colon);
}

std::string Validate(const image_t& m) {
  Checker c;
  c.Utime(m.utime);
  c.Length(m.size, m.data, "data");
  int bpp = 0;  // 0: a compressed format
  bool known = true;
  switch (m.pixel_format) {
    case image_t::PIXEL_GRAY8:
      bpp = 1;
      break;
    case image_t::PIXEL_RGB8:
    case image_t::PIXEL_BGR8:
      bpp = 3;
      break;
    case image_t::PIXEL_GRAY16:
      bpp = 2;
      break;
    case image_t::PIXEL_JPEG:
    case image_t::PIXEL_PNG:
      break;
    default:
      known = false;
      c.Require(false, "unknown pixel_format " + std::to_string(m.pixel_format));
  }
  c.Require(m.width > 0 && m.height > 0 && m.width <= 65536 && m.height <= 65536,
            "impossible image size " + std::to_string(m.width) + "x" + std::to_string(m.height));
  if (c.ok() && known && bpp == 0) {
    // Compressed: the whole file; whether it decodes to width x height is the reader's check.
    if (m.row_stride != 0)
      return "size: a compressed image has row_stride 0, not " + std::to_string(m.row_stride);
    if (m.size <= 0) return "size: a compressed image has no bytes";
    return c.reason();
  }
  if (c.ok()) {
    const long long min_stride = static_cast<long long>(m.width) * bpp;
    c.Require(m.row_stride >= min_stride, "row_stride " + std::to_string(m.row_stride) +
                                              " is less than width x bytes per pixel");
    if (c.ok() && static_cast<long long>(m.row_stride) * m.height != m.size)
      return "size: data has " + std::to_string(m.size) + " bytes, row_stride x height is " +
             std::to_string(static_cast<long long>(m.row_stride) * m.height);
  }
  return c.reason();
}

std::string Validate(const range_profile_t& m) {
  Checker c;
  c.Utime(m.utime);
  c.Length(m.n_points, m.points, "points");
  c.Require(m.columns >= 0, "negative columns " + std::to_string(m.columns));
  c.Require(m.columns == 0 || m.n_points <= m.columns,
            std::to_string(m.n_points) + " points from " + std::to_string(m.columns) + " columns");
  for (const auto& p : m.points) {
    c.Finite(p.u_px, "points.u_px");
    c.Finite(p.v_px, "points.v_px");
    c.Finite(p.X_m, "points.X_m");
    c.Finite(p.Y_m, "points.Y_m");
    c.Finite(p.Z_m, "points.Z_m");
    c.Finite(p.x_m, "points.x_m");
    c.Finite(p.z_m, "points.z_m");
    c.Finite(p.resolution_m, "points.resolution_m");
    c.Finite(p.quality, "points.quality");
    c.Finite(p.peak_contrast, "points.peak_contrast");
    c.Finite(p.width_px, "points.width_px");
    c.Require(p.resolution_m >= 0, "negative points.resolution_m");
  }
  return c.reason();
}

std::string Validate(const corner_list_t& m) {
  Checker c;
  c.Utime(m.utime);
  c.Length(m.n_segments, m.segments, "segments");
  c.Length(m.n_corners, m.corners, "corners");
  for (const auto& s : m.segments) {
    c.Finite(s.x0_m, "segments.x0_m");
    c.Finite(s.z0_m, "segments.z0_m");
    c.Finite(s.x1_m, "segments.x1_m");
    c.Finite(s.z1_m, "segments.z1_m");
    c.Finite(s.rms_m, "segments.rms_m");
  }
  for (const auto& k : m.corners) {
    c.Finite(k.x_m, "corners.x_m");
    c.Finite(k.z_m, "corners.z_m");
    if (!(k.flags & corner_t::WILDCARD_1)) c.Finite(k.theta1_rad, "corners.theta1_rad");
    if (!(k.flags & corner_t::WILDCARD_2)) c.Finite(k.theta2_rad, "corners.theta2_rad");
    c.Finite(k.covariance, "corners.covariance");
    c.Require(k.segment1 >= -1 && k.segment1 < m.n_segments && k.segment2 >= -1 &&
                  k.segment2 < m.n_segments,
              "corner segment index out of range");
  }
  return c.reason();
}

std::string Validate(const laser_spots_t& m) {
  Checker c;
  c.Utime(m.utime);
  c.Require(m.module >= 0, "module " + std::to_string(m.module) + " is negative");
  c.Length(m.n_spots, m.spots, "spots");
  c.Length(m.n_distances, m.distances, "distances");
  c.Require(m.n_distances <= 1, "more than one distance reading");
  // Only the encoding is checked here. The values (laser index, sigma, duplicates, range) are
  // checked against the module's geometry by displacement::CheckObservation, the one spot
  // validation, which civnav::convert::ToObservation, the solver and the EKF all apply.
  for (const auto& s : m.spots) {
    c.Finite(s.u_m, "spots.u_m");
    c.Finite(s.v_m, "spots.v_m");
    c.Finite(s.sigma_m, "spots.sigma_m");
    c.Require(s.screen == laser_spot_t::SCREEN_A || s.screen == laser_spot_t::SCREEN_B,
              "spot screen " + std::to_string(s.screen) + " is neither A (0) nor B (1)");
  }
  for (const auto& d : m.distances) {
    c.Finite(d.range_m, "distances.range_m");
    c.Finite(d.sigma_m, "distances.sigma_m");
  }
  return c.reason();
}

std::string Validate(const displacement_t& m) {
  Checker c;
  c.Utime(m.utime);
  c.Finite(m.pose, "pose");
  c.Finite(m.covariance, "covariance");
  c.Finite(m.residual_rms, "residual_rms");
  c.Finite(m.singular_values, "singular_values");
  c.Require(m.rank >= 0 && m.rank <= 6, "rank out of range");
  return c.reason();
}

std::string Validate(const chain_t& m) {
  Checker c;
  c.Utime(m.utime);
  c.Length(m.n_stations, m.stations, "stations");
  for (const auto& s : m.stations) {
    c.Finite(s.pose, "stations.pose");
    c.Finite(s.covariance, "stations.covariance");
  }
  return c.reason();
}

std::string Validate(const odometry_t& m) {
  Checker c;
  c.Utime(m.utime);
  c.Finite(m.dx_m, "dx_m");
  c.Finite(m.dy_m, "dy_m");
  c.Finite(m.dtheta_rad, "dtheta_rad");
  c.Finite(m.covariance, "covariance");
  c.Finite(m.x_m, "x_m");
  c.Finite(m.y_m, "y_m");
  c.Finite(m.theta_rad, "theta_rad");
  return c.reason();
}

std::string Validate(const beacon_ranges_t& m) {
  Checker c;
  c.Utime(m.utime);
  c.Length(m.n_ranges, m.ranges, "ranges");
  for (const auto& r : m.ranges) {
    c.Finite(r.range_m, "ranges.range_m");
    c.Finite(r.sigma_m, "ranges.sigma_m");
    c.Require(r.range_m >= 0 && r.sigma_m >= 0, "negative range or sigma");
  }
  return c.reason();
}

std::string Validate(const beacon_map_t& m) {
  Checker c;
  c.Utime(m.utime);
  c.Length(m.n_beacons, m.beacons, "beacons");
  for (const auto& b : m.beacons) {
    c.Finite(b.x_m, "beacons.x_m");
    c.Finite(b.y_m, "beacons.y_m");
    c.Finite(b.z_m, "beacons.z_m");
    c.Finite(b.covariance, "beacons.covariance");
  }
  return c.reason();
}

std::string Validate(const pose2d_t& m) {
  Checker c;
  c.Utime(m.utime);
  c.Finite(m.x_m, "x_m");
  c.Finite(m.y_m, "y_m");
  c.Finite(m.theta_rad, "theta_rad");
  c.Finite(m.covariance, "covariance");
  return c.reason();
}

}  // namespace civnav::runtime
