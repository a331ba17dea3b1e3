#include "lamina/planner/robot_tour.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>

#include "content_hash.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/urscript/urscript.hpp"

namespace lamina::planner {

namespace {

// Asymmetric: the first six stations' 15 pairwise distances differ from each other by at least
// 0.05 (2.5 % of the cube's edge), all twelve by at least 0.008, no two stations closer than 0.5,
// not coplanar (tests/robot_tour_test.cpp holds all of it), as the paper asks of its positions.
constexpr std::array<std::array<double, 3>, 12> kPattern = {{{0.69, -0.63, -0.75},
                                                             {-0.73, -0.36, -0.94},
                                                             {-0.95, 0.87, 0.96},
                                                             {-0.31, -0.12, 0.85},
                                                             {0.54, 0.73, -0.97},
                                                             {0.33, 0.65, 0.00},
                                                             {0.04, 0.54, 0.74},
                                                             {0.11, -0.79, -0.89},
                                                             {-0.99, -0.31, 0.68},
                                                             {-0.25, 0.30, 0.06},
                                                             {-0.50, 0.78, 0.73},
                                                             {-0.12, -0.53, 0.32}}};

}  // namespace

void RobotTourOptions::validate() const {
  if (!centre_robot_mm.allFinite() || centre_robot_mm.norm() > 1000.0)
    throw core::InvalidArgument("tour centre must be finite and within 1 m of the robot base");
  for (int k = 0; k < 3; ++k)
    if (!(half_extent_mm[k] >= 10.0 && half_extent_mm[k] <= 200.0))
      throw core::InvalidArgument(
          "tour half extents must be 10-200 mm along each axis (a smaller region makes a "
          "poorly conditioned registration; a larger one leaves the space above the patient)");
  if (stations < 6 || stations > kPattern.size())
    throw core::InvalidArgument("tour stations must be 6-12 (the paper uses 6), got " +
                                std::to_string(stations));
  if (!(speed_mm_s > 0 && speed_mm_s <= 100.0))
    throw core::InvalidArgument("tour speed must be in (0, 100] mm/s");
  if (!(dwell_s >= 0.5 && dwell_s <= 60.0))
    throw core::InvalidArgument("tour dwell must be 0.5-60 s (the probe needs time to touch)");
  if (!up_robot.allFinite() || std::abs(up_robot.norm() - 1.0) > 1e-6)
    throw core::InvalidArgument("tour up direction must be a unit vector");
  if (!(tilt_deg >= 0.0 && tilt_deg <= 30.0))
    throw core::InvalidArgument("tour tilt must be 0-30 degrees, got " + std::to_string(tilt_deg));
  if (!(acceleration_m_s2 > 0 && acceleration_m_s2 <= 2.0))
    throw core::InvalidArgument("tour acceleration must be in (0, 2] m/s^2");
}

RobotTour make_robot_tour(const RobotTourOptions& o, const Eigen::Vector3d& ball_centre_flange_mm,
                          double burr_radius_mm) {
  o.validate();
  if (!ball_centre_flange_mm.allFinite())
    throw core::InvalidArgument("the bit's ball centre is not finite");
  if (!(burr_radius_mm > 0)) throw core::InvalidArgument("burr radius must be > 0");
  RobotTour tour;
  tour.speed_mm_s = o.speed_mm_s;
  tour.dwell_s = o.dwell_s;
  tour.up_robot = o.up_robot;
  tour.tilt_deg = o.tilt_deg;
  tour.tcp_offset_mm = ball_centre_flange_mm + burr_radius_mm * Eigen::Vector3d::UnitZ();
  std::vector<urscript::ScriptWaypoint> moves;
  std::string text = "robot_tour\n";
  const Eigen::Vector3d base_rotvec = urscript::tool_rotvec_pointing_down(o.up_robot);
  const double base_angle = base_rotvec.norm();
  const Eigen::Matrix3d R_base =
      base_angle > 0 ? Eigen::AngleAxisd(base_angle, base_rotvec / base_angle).toRotationMatrix()
                     : Eigen::Matrix3d::Identity();
  // Two horizontal directions (perpendicular to up) to turn the tilt's axis in.
  const Eigen::Vector3d h1 = R_base.col(0), h2 = R_base.col(1);
  constexpr double kPi = 3.14159265358979323846;
  for (unsigned i = 0; i < o.stations; ++i) {
    const auto& u = kPattern[i];
    const Eigen::Vector3d p =
        o.centre_robot_mm + Eigen::Vector3d(u[0], u[1], u[2]).cwiseProduct(o.half_extent_mm);
    const double phi = (135.0 * i) * kPi / 180.0;
    const Eigen::Vector3d tilt_axis = std::cos(phi) * h1 + std::sin(phi) * h2;
    const Eigen::AngleAxisd rotation(
        Eigen::AngleAxisd(o.tilt_deg * kPi / 180.0, tilt_axis).toRotationMatrix() * R_base);
    const Eigen::Vector3d rv = rotation.axis() * rotation.angle();
    tour.stations_robot_mm.push_back(p);
    tour.tool_rotvecs_rad.push_back(rv);
    urscript::ScriptWaypoint w{p, o.speed_mm_s, 0.0, o.dwell_s};
    if (o.tilt_deg > 0) w.tool_rotvec_rad = rv;
    moves.push_back(w);
    text += fixed4(p.x()) + " " + fixed4(p.y()) + " " + fixed4(p.z()) + " " + fixed4(rv.x()) + " " +
            fixed4(rv.y()) + " " + fixed4(rv.z()) + "\n";
  }
  text += "v " + fixed4(o.speed_mm_s) + " dwell " + fixed4(o.dwell_s) + " a " +
          fixed4(o.acceleration_m_s2) + "\n";
  text += "tcp " + fixed4(tour.tcp_offset_mm.x()) + " " + fixed4(tour.tcp_offset_mm.y()) + " " +
          fixed4(tour.tcp_offset_mm.z()) + "\n";
  text += "up " + fixed4(o.up_robot.x()) + " " + fixed4(o.up_robot.y()) + " " +
          fixed4(o.up_robot.z()) + "\n";
  const std::string hex = content_hash_hex(text);
  tour.tour_hash = "xxh3_128:" + hex;
  urscript::ProgramOptions po;
  po.name = "lamina_tour_" + hex.substr(0, 16);
  po.tcp_offset_mm = tour.tcp_offset_mm;
  po.tool_rotvec_rad = base_rotvec;
  po.acceleration_m_s2 = o.acceleration_m_s2;
  tour.urscript = urscript::generate_program(moves, po);
  return tour;
}

std::vector<double> tour_floor_clearances_mm(const RobotTour& tour, const RobotTourOptions& o) {
  double lowest = 1e300;
  for (const auto& p : tour.stations_robot_mm) lowest = std::min(lowest, p.dot(o.up_robot));
  const double floor = lowest - kTourFloorBelowRegionMm;
  std::vector<double> out;
  for (const auto& p : tour.stations_robot_mm) out.push_back(p.dot(o.up_robot) - floor);
  return out;
}

}  // namespace lamina::planner
