// The monitor's own check that a MotionProgram runs the plan it names. A hash string proves
// nothing about the script under it: the monitor decodes the script itself (the URScript subset
// parser on the ground floor, not the planner's code) and matches it move by move against the
// active plan's waypoints. No DDS.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>

#include "lamina/safety_monitor/rules.hpp"

namespace lamina::safety_monitor {

// How closely a script must reproduce its plan. The program text carries positions to 1 um
// and speeds to 1 um/s, so anything beyond these is an edit, not rounding.
struct ProgramMatchTolerances {
  double position_mm = 0.01;
  double speed_mm_s = 0.01;
  double tool_axis_deg = 1.0;  // the tool's +z against -up beyond the plan's max_tool_tilt_deg
  double tcp_mm = 0.01;        // set_tcp against the TCP the received calibration gives
};

// Empty when the script is the plan: it parses; one set_tcp before the first move; exactly one
// movel per waypoint, in order, each at its waypoint's tip and no faster than its waypoint's
// speed or the plan's v_max; the tool's +z along -up at every move; and, given the TCP that
// the bit's calibration implies (expected_tcp_flange_mm, flange frame E), set_tcp at it.
// Otherwise the first difference, naming the move and both values.
std::string program_mismatch(const Plan& plan, const std::string& script,
                             const ProgramMatchTolerances& tolerances = {},
                             const std::optional<Eigen::Vector3d>& expected_tcp_flange_mm = {});

}  // namespace lamina::safety_monitor
