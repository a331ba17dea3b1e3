// The robot registration's tour (paper Sec. III.A, Fig. 15; METHOD §4): the arm carries its
// burr to N >= 6 stations spread asymmetrically over a region of its workspace and stands still
// at each, so that the surgeon can touch the burr's edge with the tracked probe. The tour is a
// program like any other: a content hash, URScript made by the same generator as a grinding
// plan, waypoints the safety monitors check move by move and a corridor around them. It is
// planned in the robot frame alone (there is no registration yet): the region is the lab's
// setting (where the arm may move above the patient), not a place in the image.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace lamina::planner {

struct RobotTourOptions {
  // The region's centre, burr tip G in frame R (mm), and its half sizes along x, y, z of R.
  Eigen::Vector3d centre_robot_mm = Eigen::Vector3d(-487.0, -109.0, 250.0);
  Eigen::Vector3d half_extent_mm = Eigen::Vector3d(60.0, 50.0, 30.0);
  unsigned stations = 8;     // 6 .. 12 (the paper uses 6)
  double speed_mm_s = 20.0;  // between stations (the monitors' v_max for the tour)
  double dwell_s = 3.0;      // standing still at each station for the probe's touch
  // The tool's base orientation: pointing down -up (-z_R), as when grinding a box with
  // N_d = +z_R.
  Eigen::Vector3d up_robot = Eigen::Vector3d::UnitZ();
  // At each station the bit tilts this far from -up, about a horizontal axis turned by 135
  // degrees from one station to the next (eight directions over eight stations): the
  // registration then finds the bit's ball centre in the flange frame together with
  // T_robot_tracker (touch_registration.hpp). 0: one orientation, the bit's offset error is
  // absorbed into T_robot_tracker and the bit is not calibrated. 0-30 degrees.
  double tilt_deg = 20.0;
  double acceleration_m_s2 = 0.5;
  // Throws core::InvalidArgument naming the field.
  void validate() const;
};

struct RobotTour {
  std::string tour_hash;  // "xxh3_128:<hex>" of the stations, speed, dwell, TCP and orientation
  std::vector<Eigen::Vector3d> stations_robot_mm;  // burr tips G in R, in visiting order
  std::vector<Eigen::Vector3d> tool_rotvecs_rad;   // the tool's orientation at each, in R
  double speed_mm_s = 0;
  double dwell_s = 0;
  Eigen::Vector3d tcp_offset_mm = Eigen::Vector3d::Zero();  // set_tcp: ball centre + r_b z_E
  Eigen::Vector3d up_robot = Eigen::Vector3d::UnitZ();
  double tilt_deg = 0;
  std::string urscript;
};

// Stations: a fixed pattern of 12 points in [-1, 1]^3 with no symmetry (no two pairwise
// distances equal within 5 % of the region, not coplanar), the first `stations` of it scaled
// to the region, each with its tilted orientation. ball_centre_flange_mm is the bit's ball
// centre in E (its calibration, or before one its drawing's value) and
// burr_radius_mm its radius r_b: the program's TCP is the tip, as in a grinding plan.
RobotTour make_robot_tour(const RobotTourOptions& options,
                          const Eigen::Vector3d& ball_centre_flange_mm, double burr_radius_mm);

// The height of the plane the safety monitors take as the tour's floor, along up from the
// region's lowest point (mm below it): the tour never goes lower than its region.
inline constexpr double kTourFloorBelowRegionMm = 10.0;
// Each station's clearance above that floor, in visiting order (the GrindingPath's
// floor_clearance_mm of the tour's waypoints).
std::vector<double> tour_floor_clearances_mm(const RobotTour& tour,
                                             const RobotTourOptions& options);

}  // namespace lamina::planner
