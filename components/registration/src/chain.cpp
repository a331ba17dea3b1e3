#include "lamina/registration/chain.hpp"

#include <cmath>

#include "lamina/registration/errors.hpp"

namespace lamina::registration {

Eigen::Isometry3d pose_relative_to_base(const Eigen::Isometry3d& T_camera_baseMB,
                                        const Eigen::Isometry3d& T_camera_marker) {
  return T_camera_baseMB.inverse(Eigen::Isometry) * T_camera_marker;
}

Eigen::Isometry3d chain_robot_image(const Eigen::Isometry3d& T_robot_tracker,
                                    const Eigen::Isometry3d& T_tracker_image) {
  return T_robot_tracker * T_tracker_image;
}

Eigen::Isometry3d isometry_from_pose(const Eigen::Vector3d& position_mm,
                                     const std::array<double, 4>& q, const std::string& field) {
  if (!position_mm.allFinite() || !std::isfinite(q[0]) || !std::isfinite(q[1]) ||
      !std::isfinite(q[2]) || !std::isfinite(q[3])) {
    throw RegistrationError(field, "pose has a non-finite value");
  }
  Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
  if (std::abs(quat.norm() - 1.0) > 1e-3) {
    throw RegistrationError(
        field, "quaternion is not a unit quaternion (norm " + std::to_string(quat.norm()) + ")");
  }
  quat.normalize();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = quat.toRotationMatrix();
  T.translation() = position_mm;
  return T;
}

Eigen::Isometry3d checked_rigid(const Eigen::Matrix4d& T, const std::string& field) {
  if (!T.allFinite()) throw RegistrationError(field, "has a non-finite entry");
  const Eigen::Matrix3d R = T.block<3, 3>(0, 0);
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      R.determinant() < 0.0) {
    throw RegistrationError(field, "rotation part is not a rotation (orthonormal, det +1)");
  }
  if ((T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-12) {
    throw RegistrationError(field, "last row must be 0 0 0 1");
  }
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.matrix() = T;
  return out;
}

}  // namespace lamina::registration
