// The safety_monitor component: an independent watcher that stops the arm (StopCommand, which
// the UR5 adapter turns into stopl + dashboard stop, and power off where the rule demands) and
// reports why (SafetyEvent) when the robot state, the tool, the plan, the tracker or the
// registration is not what the verified plan assumes (rules: rules.hpp). Every check runs on
// the component's own thread, raised to SCHED_FIFO when the system allows it. It latches "not
// armed" on any violation; only an OperatorCommand OPERATOR_REARM clears it, and only when no
// condition is violated any more. Redundant monitors write the same StopCommand instance
// (channel "monitor") with exclusive ownership: the strongest live one speaks, a weaker one
// takes over within the safety profile's 250 ms lease when it dies (its stops are repeated for
// stop_repeat_count * stop_repeat_ms so that one written just before the takeover still lands).
//
// Ports (prefix = `topic_prefix`, default "lamina"):
//   in  `state_topic` (<prefix>/robot/state)  lamina::RobotState  telemetry, deadline
//       state_deadline_ms (>= the writer's 3 periods)  125 / 500 Hz
//   in  <prefix>/tracker/tool_pose  lamina::ToolPose  telemetry, deadline tool_pose_deadline_ms
//       (150 ms)  20-60 Hz per tool
//   in  <prefix>/planner/path  lamina::GrindingPath  latched  per plan
//   in  <prefix>/robot/program  lamina::MotionProgram  command  per execution
//   in  <prefix>/registration/result  lamina::Registration  latched  on registration
//   in  `pairs_topic` (<prefix>/sampler/pairs)  lamina::SurfacePairs  latched  per box revision
//       (the floor the monitor derives itself)
//   in  <prefix>/registration/tool_calibration  lamina::ToolCalibration  latched  (the bit's:
//       the TCP a program must set)
//   in  <prefix>/operator/command  lamina::OperatorCommand  command (OPERATOR_REARM)  on demand
//   in  `heartbeat_topic` (lamina/system/heartbeat, not under the prefix)  lamina::Heartbeat
//       heartbeat  5 Hz per component
//   out <prefix>/safety/stop  lamina::StopCommand  safety, ownership_strength  on violation
//   out <prefix>/safety/event  lamina::SafetyEvent  safety, ownership_strength  on violation,
//       re-arm
//   out <prefix>/safety/status  lamina::SafetyStatus  heartbeat (shared)  5 Hz and on change
//
// Parameters: see README.md (one table, defaults and ranges). Besides the topics above:
// channel ("monitor"), ownership_strength (100), realtime_priority (60; 0 = normal scheduling),
// check_period_ms (1), robot_period_ms (2), state_deadline_ms (3 robot periods),
// tool_pose_deadline_ms (150), stop_repeat_count (5), dashboard_host / dashboard_port /
// dashboard_timeout_ms, calibration_tool ("bit"), require_derived_floor (false; bench.yaml
// true), plus the Thresholds fields (rules.hpp) by their names, all but max_joint_abs_rad
// (fixed).
#pragma once

#include "lamina/core/registry.hpp"

namespace lamina::safety_monitor {

void register_components(core::ComponentRegistry& registry);

}  // namespace lamina::safety_monitor
