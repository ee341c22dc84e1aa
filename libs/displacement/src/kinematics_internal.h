// Kinematics kernels shared by the solver and the EKF: the rotation and its derivatives are
// computed once per pose and reused for every beam.
#pragma once

#include <Eigen/Core>

#include "civnav/displacement/kinematics.h"

namespace civnav::displacement::internal {

// R = Rx(theta) Ry(phi) Rz(psi), its partial derivatives and the translation of a pose.
struct PoseFrame {
  Eigen::Matrix3d R;
  Eigen::Matrix3d dR[3];  // dR/dtheta, dR/dphi, dR/dpsi
  Eigen::Vector3d t;
};

void MakePoseFrame(const Vector6& P, PoseFrame* f);

// Intersection of a beam of station A (origin o, direction d in A) with screen B. uv = (q_x, q_y),
// s = distance parameter along the beam. J (2x6) and Js (1x6) are d(uv)/dP and ds/dP; either may
// be null. False when the beam is parallel to the screen or s <= 0.
bool BeamOnScreenB(const PoseFrame& f, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                   Eigen::Vector2d* uv, double* s, Eigen::Matrix<double, 2, 6>* J,
                   Eigen::Matrix<double, 1, 6>* Js);

// Intersection of a beam of station B (o, d in B) with screen A.
bool BeamOnScreenA(const PoseFrame& f, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                   Eigen::Vector2d* uv, Eigen::Matrix<double, 2, 6>* J);

// Smallest |direction.z| (in the target screen's frame) for which a beam is said to meet it.
constexpr double kMinIncidence = 1e-9;

}  // namespace civnav::displacement::internal
