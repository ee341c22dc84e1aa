// The boundary between civnav's module poses and MRPT's CPose3D.
//
// civnav's pose of a module is the paper's A_T_B = T(x,y,z) Rx(theta) Ry(phi) Rz(psi). MRPT's
// CPose3D(x, y, z, yaw, pitch, roll) is T(x,y,z) Rz(yaw) Ry(pitch) Rx(roll): the same rotation
// group, another order of angles, so the six numbers differ (except at zero rotation) while the
// transform is the same. Convert here, through the rotation matrix, and nowhere else.
#pragma once

#include <mrpt/poses/CPose3D.h>

#include "civnav/displacement/kinematics.h"

namespace civnav::convert {

/// The same rigid transform as a CPose3D (its yaw, pitch, roll are MRPT's, not the paper's).
mrpt::poses::CPose3D ToCPose3D(const displacement::Vector6& paper_pose);

/// The paper's parameters of a CPose3D's transform (theta, phi in (-pi/2, pi/2)).
displacement::Vector6 FromCPose3D(const mrpt::poses::CPose3D& pose);

}  // namespace civnav::convert
