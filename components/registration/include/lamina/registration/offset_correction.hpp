// Offset correction by contact (paper Sec. III.C, Fig. 8; METHOD §8; issue 22 step 4): the
// planner's approach came down the plan's start along -N_d and the ur5_adapter's guarded move
// met the bone at the TCP; the plan expected the bit's tip there at the approach's expected
// contact. Their difference along N_d is how much higher (+) or lower the bone stands in R than
// the registration chain puts it: T_robot_image is shifted by it along N_d. Beyond the limit,
// or without a contact within the approach, the registration is not trusted. Plain C++, no DDS.
#pragma once

#include <string>

#include <Eigen/Core>

namespace lamina::registration {

struct OffsetCorrectionOptions {
  double max_correction_mm = 1.0;  // a larger correction is refused
  // How deep the burr is in the bone when the contact force is reached (mm), added back: 0
  // unless measured on a known surface for the contact force and speed in use.
  double detection_depth_mm = 0.0;
};

struct OffsetCorrection {
  bool accepted = false;
  std::string refusal;  // what a surgeon can act on
  double delta_mm = 0;  // along N_d, + when the bone met the bit above where it was expected
  Eigen::Vector3d shift_robot_mm = Eigen::Vector3d::Zero();  // delta_mm N_d
};

// Never throws: non-finite or missing input is a refusal saying so.
OffsetCorrection correct_offset(const Eigen::Vector3d& expected_contact_robot_mm,
                                const Eigen::Vector3d& up_robot, bool contact_found,
                                const Eigen::Vector3d& contact_tcp_robot_mm,
                                const OffsetCorrectionOptions& options);

}  // namespace lamina::registration
