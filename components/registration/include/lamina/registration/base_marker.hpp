// A marker fixed on the robot's base (paper Sec. III.A, the second way of registering the
// tracker to the robot): registered once, right after a touch registration, as its pose in the
// robot frame R; on a later day T_RN follows from where the tracker sees it relative to M_B,
// without the probe, and the record's date says how old that is. While a registration holds,
// the same marker shows whether M_B moved relative to the robot (the patient or the clamp
// bumped, or the cart pushed): T_RN from the marker then disagrees with the registration's.
// Plain C++, no DDS; the record is a small JSON file.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace lamina::registration {

struct BaseMarkerRecord {
  std::string tool_id;                                               // e.g. "M_RB"
  Eigen::Isometry3d T_robot_marker = Eigen::Isometry3d::Identity();  // mm
  std::int64_t registered_unix_ns = 0;  // the touch registration it came from (its age)
  double tre_tracker_robot_mm = 0;      // that registration's predicted TRE at its target
  std::string source;                   // that registration's id and stations
  // The bit as that registration's tilted touches calibrated it (ball centre in the flange
  // frame, mm, and its predicted 1-sd): a later day without a tour plans with it, as long as the
  // same bit is mounted the same way; absent when the touches did not calibrate the bit.
  std::optional<Eigen::Vector3d> bit_ball_centre_flange_mm;
  double bit_sd_mm = 0;
};

// Throws core::Error naming the file and the field (missing, not rigid, not a number...).
BaseMarkerRecord load_base_marker(const std::string& path);
// Writes atomically (a temporary file renamed): a crash never leaves half a record.
void save_base_marker(const std::string& path, const BaseMarkerRecord& record);

// T_RN from the record and the marker seen now relative to M_B (T_N_marker).
Eigen::Isometry3d tracker_robot_from_base_marker(const BaseMarkerRecord& record,
                                                 const Eigen::Isometry3d& T_N_marker);
// The mean of rigid poses (translations averaged; rotations by the normalised mean of their
// quaternions, signs aligned with the first): for poses a few hundredths of a degree apart.
Eigen::Isometry3d mean_pose(const std::vector<Eigen::Isometry3d>& poses);
// |a p - b p|: how far two estimates of one transform put the point p apart (mm).
double disagreement_at_mm(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                          const Eigen::Vector3d& p);

}  // namespace lamina::registration
