#include "lamina/safety_monitor/program_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <variant>

#include <Eigen/Geometry>

#include "lamina/urscript/urscript.hpp"

namespace lamina::safety_monitor {

namespace {

std::string mm(const Eigen::Vector3d& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.4f, %.4f, %.4f) mm", v.x(), v.y(), v.z());
  return buf;
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", v);
  return buf;
}

}  // namespace

std::string program_mismatch(const Plan& plan, const std::string& script,
                             const ProgramMatchTolerances& tol,
                             const std::optional<Eigen::Vector3d>& expected_tcp_flange_mm) {
  urscript::Program program;
  try {
    program = urscript::parse_program(script);
  } catch (const urscript::ScriptError& e) {
    return std::string("the script does not parse: ") + e.what();
  }
  const Eigen::Vector3d down = -plan.up_direction_robot.normalized();
  std::size_t move = 0;
  std::size_t tcp_count = 0;
  for (const auto& statement : program.statements) {
    if (std::holds_alternative<urscript::SetTcp>(statement)) {
      if (move > 0)
        return "set_tcp after move " + std::to_string(move - 1) + ": the TCP changes mid-path";
      const Eigen::Vector3d tcp_mm = std::get<urscript::SetTcp>(statement).tcp.position_m * 1000.0;
      if (expected_tcp_flange_mm &&
          (!tcp_mm.allFinite() || (tcp_mm - *expected_tcp_flange_mm).norm() > tol.tcp_mm))
        return "set_tcp at " + mm(tcp_mm) + " in the flange frame, the bit's calibration gives " +
               mm(*expected_tcp_flange_mm);
      ++tcp_count;
      continue;
    }
    const auto* m = std::get_if<urscript::MoveL>(&statement);
    if (!m) continue;  // textmsg, sleep, stopl: no motion of their own
    if (move >= plan.points.size())
      return "the script has more moves than the plan's " + std::to_string(plan.points.size()) +
             " waypoints";
    const auto& want = plan.points[move];
    const Eigen::Vector3d at_mm = m->target.position_m * 1000.0;
    if (!at_mm.allFinite() || (at_mm - want.tip_robot_mm).norm() > tol.position_mm)
      return "move " + std::to_string(move) + " goes to " + mm(at_mm) +
             ", the plan's waypoint is at " + mm(want.tip_robot_mm);
    const double v_mm_s = m->v_m_s * 1000.0;
    const double limit = std::min(want.speed_mm_s, plan.v_max_mm_s);
    if (!std::isfinite(v_mm_s) || v_mm_s > limit + tol.speed_mm_s)
      return "move " + std::to_string(move) + " at " + num(v_mm_s) + " mm/s, the plan allows " +
             num(limit) + " mm/s there";
    const double angle = m->target.rotvec_rad.norm();
    const Eigen::Matrix3d R =
        angle > 0 ? Eigen::AngleAxisd(angle, m->target.rotvec_rad / angle).toRotationMatrix()
                  : Eigen::Matrix3d::Identity();
    const double off_deg =
        std::acos(std::clamp(R.col(2).dot(down), -1.0, 1.0)) * 180.0 / 3.14159265358979323846;
    if (!(off_deg <= tol.tool_axis_deg + plan.max_tool_tilt_deg))
      return "move " + std::to_string(move) + " tilts the tool " + num(off_deg) +
             " degrees away from the plan's -up (the plan allows " +
             num(tol.tool_axis_deg + plan.max_tool_tilt_deg) + ")";
    ++move;
  }
  if (tcp_count != 1)
    return "the script sets the TCP " + std::to_string(tcp_count) +
           " times before moving (want once)";
  if (move != plan.points.size())
    return "the script has " + std::to_string(move) + " moves, the plan " +
           std::to_string(plan.points.size()) + " waypoints";
  return "";
}

}  // namespace lamina::safety_monitor
