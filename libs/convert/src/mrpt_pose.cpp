#include "civnav/convert/mrpt_pose.h"

namespace civnav::convert {

mrpt::poses::CPose3D ToCPose3D(const displacement::Vector6& paper_pose) {
  const Eigen::Isometry3d T = displacement::toTransform(paper_pose);
  mrpt::math::CMatrixDouble33 R;
  mrpt::math::CVectorFixedDouble<3> t;
  for (int r = 0; r < 3; ++r) {
    t[r] = T.translation()[r];
    for (int c = 0; c < 3; ++c) R(r, c) = T.linear()(r, c);
  }
  return mrpt::poses::CPose3D(R, t);
}

displacement::Vector6 FromCPose3D(const mrpt::poses::CPose3D& pose) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const auto& R = pose.getRotationMatrix();
  for (int r = 0; r < 3; ++r) {
    T.translation()[r] = pose.translation()[r];
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = R(r, c);
  }
  return displacement::fromTransform(T);
}

}  // namespace civnav::convert
