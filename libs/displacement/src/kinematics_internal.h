// Kinematics kernels shared by the solver and the EKF: the rotation and its derivatives are
// computed once per pose and reused for every beam.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "civnav/displacement/kinematics.h"

namespace civnav::displacement::internal {

#if defined(__GNUC__)
#define CIVNAV_DISP_INLINE inline __attribute__((always_inline))
#else
#define CIVNAV_DISP_INLINE inline
#endif

// R = Rx(theta) Ry(phi) Rz(psi), its partial derivatives and the translation of a pose.
struct PoseFrame {
  Eigen::Matrix3d R;
  Eigen::Matrix3d dR[3];  // dR/dtheta, dR/dphi, dR/dpsi
  Eigen::Vector3d t;
};

void MakePoseFrame(const Vector6& P, PoseFrame* f);

// Smallest |direction.z| (in the target screen's frame) for which a beam is said to meet it.
constexpr double kMinIncidence = 1e-9;

// A beam o' + s d' in the target screen's frame, with the derivatives Do = do'/dP and
// Dd = dd'/dP (3x6 each). Intersect it with the plane z = 0.
CIVNAV_DISP_INLINE bool IntersectScreen(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                        const Eigen::Matrix<double, 3, 6>* Do,
                                        const Eigen::Matrix<double, 3, 6>* Dd, Eigen::Vector2d* uv,
                                        double* s_out, Eigen::Matrix<double, 2, 6>* J,
                                        Eigen::Matrix<double, 1, 6>* Js) {
  if (!(std::abs(d.z()) > kMinIncidence)) return false;
  const double s = -o.z() / d.z();
  if (!(s > 0.0)) return false;
  if (uv) *uv = o.head<2>() + s * d.head<2>();
  if (s_out) *s_out = s;
  if (J || Js) {
    const Eigen::Matrix<double, 1, 6> ds = -(Do->row(2) + s * Dd->row(2)) / d.z();
    if (J) {
      J->noalias() = Do->topRows<2>() + s * Dd->topRows<2>();
      J->noalias() += d.head<2>() * ds;
    }
    if (Js) *Js = ds;
  }
  return true;
}

// Intersection of a beam of station A (origin o, direction d in A) with screen B. uv = (q_x, q_y),
// s = distance parameter along the beam. J (2x6) and Js (1x6) are d(uv)/dP and ds/dP; any output
// may be null. False when the beam is parallel to the screen or s <= 0.
CIVNAV_DISP_INLINE bool BeamOnScreenB(const PoseFrame& f, const Eigen::Vector3d& o,
                                      const Eigen::Vector3d& d, Eigen::Vector2d* uv, double* s,
                                      Eigen::Matrix<double, 2, 6>* J,
                                      Eigen::Matrix<double, 1, 6>* Js) {
  // q = R^T (o - t) + s R^T d.
  const Eigen::Vector3d w = o - f.t;
  const Eigen::Vector3d ob = f.R.transpose() * w;
  const Eigen::Vector3d db = f.R.transpose() * d;
  if (!J && !Js) return IntersectScreen(ob, db, nullptr, nullptr, uv, s, nullptr, nullptr);
  Eigen::Matrix<double, 3, 6> Do, Dd;
  Do.leftCols<3>() = -f.R.transpose();
  Dd.leftCols<3>().setZero();
  for (int k = 0; k < 3; ++k) {
    Do.col(3 + k).noalias() = f.dR[k].transpose() * w;
    Dd.col(3 + k).noalias() = f.dR[k].transpose() * d;
  }
  return IntersectScreen(ob, db, &Do, &Dd, uv, s, J, Js);
}

// Intersection of a beam of station B (o, d in B) with screen A.
CIVNAV_DISP_INLINE bool BeamOnScreenA(const PoseFrame& f, const Eigen::Vector3d& o,
                                      const Eigen::Vector3d& d, Eigen::Vector2d* uv,
                                      Eigen::Matrix<double, 2, 6>* J) {
  // p = R o + t + s R d.
  const Eigen::Vector3d oa = f.R * o + f.t;
  const Eigen::Vector3d da = f.R * d;
  if (!J) return IntersectScreen(oa, da, nullptr, nullptr, uv, nullptr, nullptr, nullptr);
  Eigen::Matrix<double, 3, 6> Do, Dd;
  Do.leftCols<3>().setIdentity();
  Dd.leftCols<3>().setZero();
  for (int k = 0; k < 3; ++k) {
    Do.col(3 + k).noalias() = f.dR[k] * o;
    Dd.col(3 + k).noalias() = f.dR[k] * d;
  }
  return IntersectScreen(oa, da, &Do, &Dd, uv, nullptr, J, nullptr);
}

}  // namespace civnav::displacement::internal
