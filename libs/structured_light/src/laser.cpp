#include "civnav/structured_light/laser.h"

#include <Eigen/Geometry>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace civnav::structured_light {

bool ParsePlane(const std::string& text, Eigen::Vector4d* abcd, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = "\"" + text + "\": " + why + " (expected A,B,C,D: four numbers)";
    return false;
  };
  std::vector<std::string> parts;
  size_t start = 0;
  for (;;) {
    const size_t comma = text.find(',', start);
    parts.push_back(text.substr(start, comma == std::string::npos ? comma : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (parts.size() != 4) return fail("has " + std::to_string(parts.size()) + " values");
  const char* names[4] = {"A", "B", "C", "D"};
  Eigen::Vector4d v;
  for (int i = 0; i < 4; ++i) {
    std::string p = parts[i];
    const size_t b = p.find_first_not_of(" \t"), e = p.find_last_not_of(" \t");
    if (b == std::string::npos) return fail(std::string(names[i]) + " is empty");
    p = p.substr(b, e - b + 1);
    char* end = nullptr;
    errno = 0;
    const double x = std::strtod(p.c_str(), &end);
    if (end == p.c_str() || *end != '\0')
      return fail(std::string(names[i]) + " = \"" + p + "\" is not a number");
    if (!std::isfinite(x) || errno == ERANGE)
      return fail(std::string(names[i]) + " = \"" + p + "\" is not finite");
    v[i] = x;
  }
  *abcd = v;
  return true;
}

const char* ToString(RayStatus s) {
  switch (s) {
    case RayStatus::kOk:
      return "ok";
    case RayStatus::kParallel:
      return "parallel";
    case RayStatus::kBehind:
      return "behind";
  }
  return "unknown";
}

std::string LaserPlane::Check(const Eigen::Vector4d& abcd) {
  std::ostringstream m;
  const Eigen::Vector3d nn = abcd.head<3>();
  if (!abcd.allFinite()) {
    m << "laser plane " << abcd.transpose() << " is not finite";
  } else if (!(nn.norm() > 0)) {
    m << "laser plane " << abcd.transpose() << ": (A, B, C) = 0 is no plane";
  } else if (std::abs(abcd[3]) / nn.norm() < 1e-9) {
    m << "laser plane " << abcd.transpose()
      << " passes through the camera centre (D = 0): the stripe cannot be triangulated";
  } else if ((Eigen::Vector3d::UnitX() - nn.normalized().x() * nn.normalized()).norm() < 1e-6) {
    m << "laser plane " << abcd.transpose()
      << " has the camera x axis as its normal: the profile frame's x_p is undefined";
  }
  return m.str();
}

void LaserPlane::Init(const Eigen::Vector4d& abcd) {
  abcd_ = abcd;
  const double norm = abcd.head<3>().norm();
  n_ = abcd.head<3>() / norm;
  d_ = abcd[3] / norm;
  origin_ = -d_ * n_;
  const Eigen::Vector3d xp = (Eigen::Vector3d::UnitX() - n_.x() * n_).normalized();
  Eigen::Vector3d zp = n_.cross(xp);
  const double fwd = zp.z();
  if (fwd < 0 || (std::abs(fwd) < 1e-12 && zp.y() < 0)) zp = -zp;
  const Eigen::Vector3d yp = zp.cross(xp);
  R_.row(0) = xp.transpose();
  R_.row(1) = yp.transpose();
  R_.row(2) = zp.transpose();
}

LaserPlane::LaserPlane(const Eigen::Vector4d& abcd) {
  const std::string error = Check(abcd);
  if (!error.empty()) throw std::invalid_argument("structured_light::LaserPlane: " + error);
  Init(abcd);
}

std::optional<LaserPlane> LaserPlane::Create(const Eigen::Vector4d& abcd, std::string* error) {
  const std::string e = Check(abcd);
  if (!e.empty()) {
    if (error) *error = e;
    return std::nullopt;
  }
  LaserPlane p;
  p.Init(abcd);
  return p;
}

LaserPlane LaserPlane::Paper(double alpha_rad, double p_y_m) {
  return LaserPlane(Eigen::Vector4d(0, std::cos(alpha_rad), -std::sin(alpha_rad), p_y_m));
}

Eigen::Vector3d LaserPlane::ToProfile(const Eigen::Vector3d& x) const { return R_ * (x - origin_); }

Eigen::Vector3d LaserPlane::ToCamera(const Eigen::Vector3d& p) const {
  return R_.transpose() * p + origin_;
}

std::optional<Eigen::Vector3d> LaserPlane::Intersect(const Eigen::Vector2d& q, RayStatus* status,
                                                     Eigen::Matrix<double, 3, 2>* dX_dq) const {
  const Eigen::Vector3d ray(q.x(), q.y(), 1.0);
  const double nr = n_.dot(ray);
  if (!(std::abs(nr) >= 1e-12 * ray.norm())) {
    if (status) *status = RayStatus::kParallel;
    return std::nullopt;
  }
  const double t = -d_ / nr;
  if (!(t > 0)) {
    if (status) *status = RayStatus::kBehind;
    return std::nullopt;
  }
  if (dX_dq) {
    // X = t ray, t = -d/(n.ray): dX/dq = t (I - ray n^T / (n.ray)) [e_x e_y].
    const Eigen::Matrix3d M = t * (Eigen::Matrix3d::Identity() - ray * n_.transpose() / nr);
    *dX_dq = M.leftCols<2>();
  }
  if (status) *status = RayStatus::kOk;
  return t * ray;
}

std::optional<Eigen::Vector2d> PaperProfilePoint(double alpha_rad, double p_y_m,
                                                 const Eigen::Vector2d& q) {
  const double s = std::sin(alpha_rad), c = std::cos(alpha_rad);
  const double den = s - c * q.y();
  if (std::abs(den) < 1e-12) return std::nullopt;
  const double zc = p_y_m / den;
  if (!(zc > 0)) return std::nullopt;
  return Eigen::Vector2d(zc * q.x(), zc * (s * q.y() + c));
}

}  // namespace civnav::structured_light
