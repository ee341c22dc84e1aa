#include "civnav/displacement/kinematics.h"

#include <cmath>
#include <sstream>

#include "kinematics_internal.h"

namespace civnav::displacement {
namespace internal {

void MakePoseFrame(const Vector6& P, PoseFrame* f) {
  const double ct = std::cos(P[kTheta]), st = std::sin(P[kTheta]);
  const double cp = std::cos(P[kPhi]), sp = std::sin(P[kPhi]);
  const double cs = std::cos(P[kPsi]), ss = std::sin(P[kPsi]);
  Eigen::Matrix3d& R = f->R;
  R << cp * cs, -cp * ss, sp,                                    //
      ct * ss + st * sp * cs, ct * cs - st * sp * ss, -st * cp,  //
      st * ss - ct * sp * cs, st * cs + ct * sp * ss, ct * cp;
  // dR/dtheta = [e_x]x R.
  f->dR[0].row(0).setZero();
  f->dR[0].row(1) = -R.row(2);
  f->dR[0].row(2) = R.row(1);
  // dR/dphi = [a]x R with a = Rx e_y = (0, ct, st).
  f->dR[1].row(0) = -st * R.row(1) + ct * R.row(2);
  f->dR[1].row(1) = st * R.row(0);
  f->dR[1].row(2) = -ct * R.row(0);
  // dR/dpsi = R [e_z]x.
  f->dR[2].col(0) = R.col(1);
  f->dR[2].col(1) = -R.col(0);
  f->dR[2].col(2).setZero();
  f->t = P.head<3>();
}

}  // namespace internal

Eigen::Isometry3d toTransform(const Vector6& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = p.head<3>();
  T.linear() = (Eigen::AngleAxisd(p[kTheta], Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(p[kPhi], Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(p[kPsi], Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
  return T;
}

Vector6 fromTransform(const Eigen::Isometry3d& T) {
  // R = Rx Ry Rz: R(0,2) = sin(phi), R(1,2) = -sin(theta)cos(phi), R(2,2) = cos(theta)cos(phi),
  // R(0,0) = cos(phi)cos(psi), R(0,1) = -cos(phi)sin(psi).
  const Eigen::Matrix3d R = T.linear();
  Vector6 p;
  p.head<3>() = T.translation();
  const double sp = std::max(-1.0, std::min(1.0, R(0, 2)));
  p[kPhi] = std::asin(sp);
  p[kTheta] = std::atan2(-R(1, 2), R(2, 2));
  p[kPsi] = std::atan2(-R(0, 1), R(0, 0));
  return p;
}

namespace {

bool CheckBeam(const char* what, const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
               double target_z_sign, double nominal, std::string* error) {
  std::ostringstream m;
  if (!origin.allFinite()) {
    m << what << ".origin_m is not finite";
  } else if (!direction.allFinite()) {
    m << what << ".direction is not finite";
  } else if (direction.norm() == 0.0) {
    m << what << ".direction is zero (must be a unit vector)";
  } else if (std::abs(direction.norm() - 1.0) > 1e-6) {
    m << what << ".direction has norm " << direction.norm() << " (must be a unit vector)";
  } else if (!(direction.z() * target_z_sign > internal::kMinIncidence)) {
    m << what << ".direction.z = " << direction.z()
      << ": the beam is parallel to, or points away from, the screen it must hit (need "
      << (target_z_sign > 0 ? "> 0)" : "< 0)");
  } else if (!((target_z_sign > 0 ? nominal - origin.z() : origin.z() + nominal) /
                   std::abs(direction.z()) >
               0.0)) {
    m << what << ".origin_m.z = " << origin.z()
      << " lies beyond the other station's screen at the nominal distance " << nominal;
  } else {
    return true;
  }
  if (error) *error = m.str();
  return false;
}

}  // namespace

bool ModuleGeometry::IsValid(std::string* error) const {
  auto fail = [error](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!std::isfinite(nominal_distance_m) || nominal_distance_m <= 0.0) {
    std::ostringstream m;
    m << "nominal_distance_m = " << nominal_distance_m << " (must be finite and > 0)";
    return fail(m.str());
  }
  if (lasers_a.size() > static_cast<size_t>(kMaxLasersPerStation)) {
    std::ostringstream m;
    m << "lasers_a has " << lasers_a.size() << " lasers (at most " << kMaxLasersPerStation << ")";
    return fail(m.str());
  }
  if (lasers_b.size() > static_cast<size_t>(kMaxLasersPerStation)) {
    std::ostringstream m;
    m << "lasers_b has " << lasers_b.size() << " lasers (at most " << kMaxLasersPerStation << ")";
    return fail(m.str());
  }
  if (lasers_a.empty() && lasers_b.empty()) return fail("lasers_a and lasers_b are both empty");
  for (size_t i = 0; i < lasers_a.size(); ++i) {
    const std::string what = "lasers_a[" + std::to_string(i) + "]";
    if (!CheckBeam(what.c_str(), lasers_a[i].origin_m, lasers_a[i].direction, +1.0,
                   nominal_distance_m, error))
      return false;
  }
  for (size_t i = 0; i < lasers_b.size(); ++i) {
    const std::string what = "lasers_b[" + std::to_string(i) + "]";
    if (!CheckBeam(what.c_str(), lasers_b[i].origin_m, lasers_b[i].direction, -1.0,
                   nominal_distance_m, error))
      return false;
  }
  if (distance_meter && !CheckBeam("distance_meter", distance_meter->origin_m,
                                   distance_meter->direction, +1.0, nominal_distance_m, error))
    return false;
  return true;
}

ModuleGeometry ModuleGeometry::Paper() {
  ModuleGeometry g;
  g.lasers_a = {Laser{{0, 1.0, 0}, {0, 0, 1}}, Laser{{0, 0.9, 0}, {0, 0, 1}}};
  g.lasers_b = {Laser{{0, 1.0, 0}, {0, 0, -1}}, Laser{{0, 0.9, 0}, {0, 0, -1}}};
  g.nominal_distance_m = 100.0;
  return g;
}

bool ModuleGeometry::AllBeamsParallel() const {
  const Eigen::Vector3d* ref = nullptr;
  for (const auto* set : {&lasers_a, &lasers_b}) {
    for (const Laser& l : *set) {
      if (!ref) {
        ref = &l.direction;
      } else if (ref->normalized().cross(l.direction.normalized()).norm() > 1e-12) {
        return false;
      }
    }
  }
  return true;
}

bool PredictSpot(const ModuleGeometry& g, const Vector6& P, Screen screen, int laser,
                 Eigen::Vector2d* uv, Eigen::Matrix<double, 2, 6>* J) {
  const std::vector<Laser>& lasers = screen == Screen::kA ? g.lasers_b : g.lasers_a;
  if (laser < 0 || laser >= static_cast<int>(lasers.size())) return false;
  internal::PoseFrame f;
  internal::MakePoseFrame(P, &f);
  const Laser& l = lasers[laser];
  Eigen::Vector2d tmp_uv;
  Eigen::Matrix<double, 2, 6> tmp_J;
  const bool ok =
      screen == Screen::kA
          ? internal::BeamOnScreenA(f, l.origin_m, l.direction, &tmp_uv, J ? &tmp_J : nullptr)
          : internal::BeamOnScreenB(f, l.origin_m, l.direction, &tmp_uv, nullptr,
                                    J ? &tmp_J : nullptr, nullptr);
  if (!ok) return false;
  if (uv) *uv = tmp_uv;
  if (J) *J = tmp_J;
  return true;
}

bool PredictRange(const ModuleGeometry& g, const Vector6& P, double* range,
                  Eigen::Matrix<double, 1, 6>* J) {
  if (!g.distance_meter) return false;
  internal::PoseFrame f;
  internal::MakePoseFrame(P, &f);
  double s = 0.0;
  Eigen::Matrix<double, 2, 6> Juv;
  Eigen::Matrix<double, 1, 6> Js;
  if (!internal::BeamOnScreenB(f, g.distance_meter->origin_m, g.distance_meter->direction, nullptr,
                               &s, J ? &Juv : nullptr, J ? &Js : nullptr))
    return false;
  // Directions are unit vectors, so the beam parameter is the range.
  if (range) *range = s;
  if (J) *J = Js;
  return true;
}

Observation PredictAll(const ModuleGeometry& g, const Vector6& P, double sigma_m) {
  Observation obs;
  obs.spots.reserve(g.lasers_a.size() + g.lasers_b.size());
  for (Screen screen : {Screen::kA, Screen::kB}) {
    const int n = static_cast<int>(screen == Screen::kA ? g.lasers_b.size() : g.lasers_a.size());
    for (int i = 0; i < n; ++i) {
      Spot spot;
      spot.screen = screen;
      spot.laser = i;
      spot.sigma_m = sigma_m;
      if (PredictSpot(g, P, screen, i, &spot.uv_m, nullptr)) obs.spots.push_back(spot);
    }
  }
  double range = 0.0;
  if (PredictRange(g, P, &range, nullptr)) {
    obs.range_m = range;
    obs.range_sigma_m = sigma_m;
  }
  return obs;
}

}  // namespace civnav::displacement
