// Frames and the registration chain (METHOD §4, Eq. 9).
// The tracker reports every marker in its camera frame; the navigation frame N is the base
// marker M_B, fixed near the patient, so the camera may be moved during the operation without
// changing any coordinate in N (paper, Sec. III.A). T_AB maps coordinates in B into A.
#pragma once

#include <Eigen/Geometry>

#include <array>
#include <string>

namespace lamina::registration {

// T_N_marker = T_camera_MB^-1 * T_camera_marker.
Eigen::Isometry3d pose_relative_to_base(const Eigen::Isometry3d& T_camera_baseMB,
                                        const Eigen::Isometry3d& T_camera_marker);

// Eq. 9 (the paper prints the product in the other order; with T_AB mapping B into A the image
// is mapped into the tracker first): T_RI = T_RN * T_NI.
Eigen::Isometry3d chain_robot_image(const Eigen::Isometry3d& T_robot_tracker,
                                    const Eigen::Isometry3d& T_tracker_image);

// Pose from a position and a unit quaternion (scalar first, as in common.idl). Throws
// RegistrationError(field) for non-finite values or a quaternion whose norm is not 1 within 1e-3
// (it is normalised within that tolerance: tracker quaternions come with ~1e-4 rounding).
Eigen::Isometry3d isometry_from_pose(const Eigen::Vector3d& position_mm,
                                     const std::array<double, 4>& quaternion_wxyz,
                                     const std::string& field);

// Checks a 4x4 homogeneous matrix is rigid (finite, orthonormal rotation with det +1 within
// 1e-6, last row 0 0 0 1) and returns it; RegistrationError(field) otherwise.
Eigen::Isometry3d checked_rigid(const Eigen::Matrix4d& T, const std::string& field);

}  // namespace lamina::registration
