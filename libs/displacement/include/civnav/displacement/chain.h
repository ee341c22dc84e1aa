// Chains of modules along a long structure (paper Fig. 4). Station 0's frame is A_0; station k
// (k >= 1) is module k-1's station B, whose frame is B_{k-1}; it also carries module k's
// station A, rigidly mounted: mounts[k] = station_k_T_A_k (identity by default).
//   0_T_station(k+1) = 0_T_station(k) * mounts[k] * A_k_T_B_k.
// The modules are measured independently, so covariances are propagated to first order.
#pragma once

#include <vector>

#include "civnav/displacement/kinematics.h"

namespace civnav::displacement {

// A station's pose 0_T_station as [x y z theta phi psi] (see toTransform) and its covariance,
// ordered x y z theta phi psi.
struct StationPose {
  Vector6 pose = Vector6::Zero();
  Matrix6 covariance = Matrix6::Zero();
};

// Returns N+1 stations for N modules; [0] is the identity with zero covariance. mounts is empty
// (all identity) or has N entries (mounts[k] for module k). Throws std::invalid_argument on
// mismatched sizes.
std::vector<StationPose> ComposeChain(const std::vector<Vector6>& module_poses,
                                      const std::vector<Matrix6>& module_covariances,
                                      const std::vector<Eigen::Isometry3d>& mounts);

// c = fromTransform(toTransform(a) * M * toTransform(b)) and its Jacobians dc/da, dc/db
// (either may be null). Valid away from phi = +-pi/2.
Vector6 ComposePoses(const Vector6& a, const Eigen::Isometry3d& M, const Vector6& b, Matrix6* J_a,
                     Matrix6* J_b);

// The change of a station between a reference epoch and now, both 0_T_station:
//   d = [t_now - t_ref, angles(R_ref^T R_now)]
// (translation in station 0's frame, rotation in the reference's, paper's angles), and its
// Jacobians dd/dref and dd/dnow (either may be null). Valid away from phi = +-pi/2.
Vector6 DisplacementBetween(const Vector6& ref, const Vector6& now, Matrix6* J_ref, Matrix6* J_now);

// d and its covariance J_ref C_ref J_ref^T + J_now C_now J_now^T, for independent epochs.
StationPose StationDisplacement(const StationPose& ref, const StationPose& now);

}  // namespace civnav::displacement
