#include "lamina/planner/contact_approach.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <Eigen/Geometry>

#include "content_hash.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/urscript/urscript.hpp"

namespace lamina::planner {

namespace {

std::string text3(const Eigen::Vector3d& v) {
  return fixed4(v.x()) + " " + fixed4(v.y()) + " " + fixed4(v.z());
}

}  // namespace

void ContactApproachOptions::validate() const {
  auto within = [](double v, double lo, double hi, const char* name) {
    if (!(std::isfinite(v) && v >= lo && v <= hi))
      throw core::InvalidArgument(std::string(name) + " must be in [" + fixed4(lo) + ", " +
                                  fixed4(hi) + "], got " + std::to_string(v));
  };
  within(clearance_mm, 0.5, 20.0, "contact clearance_mm");
  within(depth_mm, 0.1, 5.0, "contact depth_mm");
  within(speed_mm_s, 0.05, 5.0, "contact speed_mm_s");
  within(travel_speed_mm_s, 1.0, 100.0, "contact travel_speed_mm_s");
  within(contact_force_n, 0.1, 20.0, "contact_force_n");
  within(acceleration_m_s2, 0.01, 2.0, "contact acceleration_m_s2");
}

ContactApproach make_contact_approach(const Plan& plan, const ContactApproachOptions& o) {
  o.validate();
  if (!plan.verified())
    throw core::InvalidArgument("no verified plan to correct (the offset is measured for one)");
  if (!plan.registration)
    throw core::InvalidArgument("plan " + plan.plan_hash + " has no registration");
  const auto& w = plan.waypoints();
  const auto& grid = plan.planning_grid;
  const Eigen::Matrix4d& T = plan.registration->T_robot_image;
  const Eigen::Vector3d up = plan.up_robot.normalized();
  const double r_b = plan.options.layers.burr_radius_mm;
  // The upper surface in R, and which of its cells lie on the grid's edge.
  std::vector<Eigen::Vector3d> upper(grid.cells.size());
  std::vector<bool> usable(grid.cells.size(), false), edge(grid.cells.size(), false);
  for (std::size_t k = 0; k < grid.cells.size(); ++k) {
    const auto& cell = grid.cells[k];
    usable[k] = cell.usable();
    upper[k] = (T * cell.upper_image_mm.homogeneous()).head<3>();
    edge[k] =
        cell.row == 0 || cell.col == 0 || cell.row + 1 == grid.rows || cell.col + 1 == grid.cols;
  }
  auto across = [&](const Eigen::Vector3d& d) { return (d - d.dot(up) * up).norm(); };
  std::size_t start = w.size();
  double best_rise = 1e300, best_height = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (w[i].kind != WaypointKind::Cut || w[i].layer != 0 || w[i].cell >= grid.cells.size())
      continue;
    const Eigen::Vector3d& q = upper[w[i].cell];
    bool inside = true;
    double height = q.dot(up);  // of the tip at first contact: the ball's lowest point
    for (std::size_t k = 0; k < grid.cells.size() && inside; ++k) {
      const double rho = across(upper[k] - q);
      if (edge[k] && rho < r_b) inside = false;  // the ball would overhang the grid
      if (usable[k] && rho < r_b)
        height = std::max(height, upper[k].dot(up) - (r_b - std::sqrt(r_b * r_b - rho * rho)));
    }
    const double rise = height - q.dot(up);
    if (inside && rise < best_rise - 1e-9) {
      best_rise = rise;
      best_height = height;
      start = i;
    }
  }
  if (start == w.size())
    throw core::InvalidArgument("plan " + plan.plan_hash +
                                " has no cut on its contact layer at least r_b inside the "
                                "box's edge (a larger box, or a finer light grid)");
  ContactApproach a;
  a.plan_hash = plan.plan_hash;
  a.start_waypoint = start;
  a.up_robot = up;
  const Eigen::Vector3d& q = upper[w[start].cell];
  a.local_rise_mm = best_rise;
  a.expected_contact_robot_mm = q + (best_height - q.dot(up)) * up;
  a.start_robot_mm = a.expected_contact_robot_mm + o.clearance_mm * up;
  double safe = a.start_robot_mm.dot(up) + o.entry_height_mm;
  for (const auto& p : w) safe = std::max(safe, p.tip_robot_mm.dot(up));
  const double rise = safe - a.start_robot_mm.dot(up);
  a.entry_robot_mm = a.start_robot_mm + rise * up;
  a.end_robot_mm = a.expected_contact_robot_mm - o.depth_mm * up;
  // Above the plan's floor: the start waypoint's clearance is its tip's, moved with the point.
  const double tip_height = w[start].tip_robot_mm.dot(up);
  const double floor_height = tip_height - w[start].floor_clearance_mm;
  a.entry_floor_clearance_mm = a.entry_robot_mm.dot(up) - floor_height;
  a.start_floor_clearance_mm = a.start_robot_mm.dot(up) - floor_height;
  a.end_floor_clearance_mm = a.end_robot_mm.dot(up) - floor_height;
  if (a.end_floor_clearance_mm < 0) {
    char why[256];
    std::snprintf(why, sizeof why,
                  "the bone at the plan's start (waypoint %zu) stands %.2f mm above its floor: an "
                  "approach %.2f mm past the expected contact would pass the floor (lower "
                  "contact_depth_mm, or start the box where the lamina is thicker)",
                  start, w[start].floor_clearance_mm, o.depth_mm);
    throw core::InvalidArgument(why);
  }
  a.speed_mm_s = o.speed_mm_s;
  a.travel_speed_mm_s = o.travel_speed_mm_s;
  a.contact_force_n = o.contact_force_n;
  a.tcp_offset_mm =
      plan.options.tcp_offset_mm + plan.options.layers.burr_radius_mm * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d rotvec = urscript::tool_rotvec_pointing_down(up);
  std::string text = "contact_approach\n" + plan.plan_hash + "\n" + text3(a.entry_robot_mm) + "\n" +
                     text3(a.start_robot_mm) + "\n" + text3(a.end_robot_mm) + "\n" +
                     text3(a.tcp_offset_mm) + "\n" + text3(rotvec) + "\nv " +
                     fixed4(o.travel_speed_mm_s) + " " + fixed4(o.speed_mm_s) + " f " +
                     fixed4(o.contact_force_n) + " a " + fixed4(o.acceleration_m_s2) + "\n";
  const std::string hex = content_hash_hex(text);
  a.approach_hash = "xxh3_128:" + hex;
  const std::vector<urscript::ScriptWaypoint> moves = {
      {a.entry_robot_mm, o.travel_speed_mm_s, 0.0},
      {a.start_robot_mm, o.travel_speed_mm_s, 0.0},
      {a.end_robot_mm, o.speed_mm_s, 0.0},
  };
  urscript::ProgramOptions po;
  po.name = "lamina_contact_" + hex.substr(0, 16);
  po.tcp_offset_mm = a.tcp_offset_mm;
  po.tool_rotvec_rad = rotvec;
  po.acceleration_m_s2 = o.acceleration_m_s2;
  a.urscript = urscript::generate_program(moves, po);
  return a;
}

}  // namespace lamina::planner
