// Offset correction by contact, the planner's part (paper Sec. III.C, Fig. 8; METHOD §8): before
// the first layer the arm approaches the plan's start slowly along its pair line (-N_d) until
// the force shows contact. The approach is a program like any other: a content hash, URScript
// from the same generator, two waypoints the safety monitors check (the start above the bone,
// the end no deeper than the correction the registration would accept), and a guarded move
// (MotionProgram.stop_on_force_n) that the ur5_adapter stops at the contact force. Where the
// contact happened against where the plan expected it is the registration component's to turn
// into a correction (or a refusal); the planner then plans again under the corrected
// registration, so the shifted plan is verified again and has a new hash. No DDS.
#pragma once

#include <string>

#include <Eigen/Core>

#include "lamina/planner/plan.hpp"

namespace lamina::planner {

struct ContactApproachOptions {
  double clearance_mm = 3.0;  // the start, this far above the expected contact along N_d
  // The arm comes down to the start from this far above it (vertically: the lamina's
  // neighbours outside the box may stand higher than the box's own retract height).
  double entry_height_mm = 20.0;
  // The end, this far below it: the deepest contact the approach looks for (the registration's
  // max_offset_correction_mm: a contact deeper than that is not trusted anyway).
  double depth_mm = 1.0;
  // The approach's speed. The simulator's force comes from the bone removed per second, so it
  // crosses the contact force after a shallower cut the faster the approach (2 mm/s and 1 N:
  // a few hundredths of a millimetre plus the voxel's quantisation); the arm stops within
  // microns of the crossing at this speed.
  double speed_mm_s = 2.0;
  double travel_speed_mm_s = 10.0;  // to the start
  double contact_force_n = 1.0;     // the guarded move stops here
  double acceleration_m_s2 = 0.5;
  // Throws core::InvalidArgument naming the field.
  void validate() const;
};

struct ContactApproach {
  std::string approach_hash;  // "xxh3_128:<hex>" of the points, speeds, force, TCP and orientation
  std::string plan_hash;      // the plan it corrects
  std::size_t start_waypoint = 0;  // the contact layer's cut waypoint the approach goes down at
  // Where the tip meets the bone if the registration is right: the ball (radius r_b) coming
  // down along -N_d first touches the highest point of the upper surface under it, so a sloped
  // surface meets it before its own pair's point does.
  Eigen::Vector3d expected_contact_robot_mm = Eigen::Vector3d::Zero();
  double local_rise_mm = 0;  // how much earlier than its own pair's point (0 on a flat top)
  // Above the start at the plan's safe height (its highest waypoint along N_d): the arm comes
  // from wherever it stands (the tour's last station) without crossing the lamina's curve.
  Eigen::Vector3d entry_robot_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d start_robot_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d end_robot_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d up_robot = Eigen::Vector3d::UnitZ();
  double entry_floor_clearance_mm = 0, start_floor_clearance_mm = 0,
         end_floor_clearance_mm = 0;  // above the plan's NLS
  double speed_mm_s = 0, travel_speed_mm_s = 0, contact_force_n = 0;
  Eigen::Vector3d tcp_offset_mm = Eigen::Vector3d::Zero();  // set_tcp, the plan's
  std::string urscript;
};

// The approach for a verified plan: at the contact layer's cut waypoint whose pair lies at least
// r_b inside the grid's edge (the ball's footprint within the sampled surface: the bone outside
// the box is unknown) and whose surface
// under the ball rises least (the flattest: a contact on a slope depends on where the ball
// meets it), the first such in the path; from entry_height_mm above the start down to it at the
// travel speed, then along -up at the approach speed. Throws core::InvalidArgument for a plan that
// is not verified or has no such waypoint, and when the end would lie below the plan's floor (the
// bone there is thinner than depth_mm above it), naming the figures.
ContactApproach make_contact_approach(const Plan& plan, const ContactApproachOptions& options);

}  // namespace lamina::planner
