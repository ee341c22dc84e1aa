#include "civnav/displacement/chain.h"

#include <Eigen/LU>
#include <stdexcept>

#include "kinematics_internal.h"

namespace civnav::displacement {
namespace {

inline Eigen::Vector3d Vee(const Eigen::Matrix3d& W) {
  return Eigen::Vector3d(0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)),
                         0.5 * (W(1, 0) - W(0, 1)));
}

// E maps angle rates (theta, phi, psi) to the body angular velocity of R = Rx Ry Rz:
// R^T dR = [E d(angles)]x.
Eigen::Matrix3d AngleRateMap(const Vector6& p) {
  const Eigen::Matrix3d Ry =
      Eigen::AngleAxisd(p[kPhi], Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d Rz =
      Eigen::AngleAxisd(p[kPsi], Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Matrix3d E;
  E.col(0) = Rz.transpose() * Ry.transpose() * Eigen::Vector3d::UnitX();
  E.col(1) = Rz.transpose() * Eigen::Vector3d::UnitY();
  E.col(2) = Eigen::Vector3d::UnitZ();
  return E;
}

}  // namespace

Vector6 ComposePoses(const Vector6& a, const Eigen::Isometry3d& M, const Vector6& b, Matrix6* J_a,
                     Matrix6* J_b) {
  internal::PoseFrame fa, fb;
  internal::MakePoseFrame(a, &fa);
  internal::MakePoseFrame(b, &fb);
  const Eigen::Matrix3d RM = M.linear();
  const Eigen::Vector3d tM = M.translation();
  const Eigen::Matrix3d Rc = fa.R * RM * fb.R;
  Eigen::Isometry3d Tc = Eigen::Isometry3d::Identity();
  Tc.linear() = Rc;
  Tc.translation() = fa.t + fa.R * (tM + RM * fb.t);
  const Vector6 c = fromTransform(Tc);
  if (!J_a && !J_b) return c;
  const Eigen::Matrix3d Einv = AngleRateMap(c).inverse();
  if (J_a) {
    J_a->setZero();
    J_a->topLeftCorner<3, 3>().setIdentity();
    const Eigen::Vector3d lever = tM + RM * fb.t;
    const Eigen::Matrix3d right = RM * fb.R;
    for (int k = 0; k < 3; ++k) {
      J_a->block<3, 1>(0, 3 + k) = fa.dR[k] * lever;
      J_a->block<3, 1>(3, 3 + k) = Einv * Vee(Rc.transpose() * fa.dR[k] * right);
    }
  }
  if (J_b) {
    J_b->setZero();
    J_b->topLeftCorner<3, 3>() = fa.R * RM;
    for (int k = 0; k < 3; ++k) {
      J_b->block<3, 1>(0, 3 + k).setZero();
      J_b->block<3, 1>(3, 3 + k) = Einv * Vee(fb.R.transpose() * fb.dR[k]);
    }
  }
  return c;
}

Vector6 DisplacementBetween(const Vector6& ref, const Vector6& now, Matrix6* J_ref,
                            Matrix6* J_now) {
  internal::PoseFrame fr, fn;
  internal::MakePoseFrame(ref, &fr);
  internal::MakePoseFrame(now, &fn);
  Eigen::Isometry3d rot = Eigen::Isometry3d::Identity();
  const Eigen::Matrix3d Rd = fr.R.transpose() * fn.R;
  rot.linear() = Rd;
  Vector6 d = fromTransform(rot);
  d.head<3>() = fn.t - fr.t;
  if (!J_ref && !J_now) return d;
  // Body perturbations of Rd: Rd^T dRd = Rd^T dR_ref^T R_now (reference) or R_now^T dR_now (now),
  // mapped to angle changes by the inverse angle-rate map at d.
  const Eigen::Matrix3d Einv = AngleRateMap(d).inverse();
  if (J_ref) {
    J_ref->setZero();
    J_ref->topLeftCorner<3, 3>() = -Eigen::Matrix3d::Identity();
    for (int k = 0; k < 3; ++k)
      J_ref->block<3, 1>(3, 3 + k) = Einv * Vee(Rd.transpose() * fr.dR[k].transpose() * fn.R);
  }
  if (J_now) {
    J_now->setZero();
    J_now->topLeftCorner<3, 3>().setIdentity();
    for (int k = 0; k < 3; ++k)
      J_now->block<3, 1>(3, 3 + k) = Einv * Vee(fn.R.transpose() * fn.dR[k]);
  }
  return d;
}

StationPose StationDisplacement(const StationPose& ref, const StationPose& now) {
  Matrix6 Jr, Jn;
  StationPose d;
  d.pose = DisplacementBetween(ref.pose, now.pose, &Jr, &Jn);
  const Matrix6 C = Jr * ref.covariance * Jr.transpose() + Jn * now.covariance * Jn.transpose();
  d.covariance = 0.5 * (C + C.transpose());
  return d;
}

std::vector<StationPose> ComposeChain(const std::vector<Vector6>& module_poses,
                                      const std::vector<Matrix6>& module_covariances,
                                      const std::vector<Eigen::Isometry3d>& mounts) {
  const size_t n = module_poses.size();
  if (module_covariances.size() != n)
    throw std::invalid_argument("displacement::ComposeChain: " + std::to_string(n) +
                                " module poses but " + std::to_string(module_covariances.size()) +
                                " covariances");
  if (!mounts.empty() && mounts.size() != n)
    throw std::invalid_argument("displacement::ComposeChain: " + std::to_string(n) +
                                " modules but " + std::to_string(mounts.size()) +
                                " mounts (give none or one per module)");
  std::vector<StationPose> stations(n + 1);
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Isometry3d M = mounts.empty() ? Eigen::Isometry3d::Identity() : mounts[k];
    Matrix6 Ja, Jb;
    const StationPose& s = stations[k];
    StationPose& next = stations[k + 1];
    next.pose = ComposePoses(s.pose, M, module_poses[k], &Ja, &Jb);
    Matrix6 C = Ja * s.covariance * Ja.transpose() + Jb * module_covariances[k] * Jb.transpose();
    next.covariance = 0.5 * (C + C.transpose());
  }
  return stations;
}

}  // namespace civnav::displacement
