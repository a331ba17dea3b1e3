// The ur5_adapter component: the UR5 controller on the Lamina topics. It publishes the
// controller's state (RTDE 30004, or the real-time port 30003) at the robot's rate, runs a verified
// MotionProgram only after an explicit operator EXECUTE naming its plan, reports progress and
// completion, and stops the arm at once on a StopCommand (stopl on the script port, stop on the
// dashboard, power off when asked). A dropped or stalled stream is reported (MotionStatus FAULT,
// RobotState connected = false) and reconnected with backoff; after a reconnect or a protective
// stop the arm does not move again until a new operator EXECUTE (no silent resume).
//
// Ports (prefix = `topic_prefix`, default "lamina"):
//   out <prefix>/robot/state          lamina::RobotState       telemetry (deadline 3 periods)
//                                      125 Hz CB3 / 500 Hz e-Series; 10 Hz connected=false while
//                                      the stream is down
//   out <prefix>/robot/motion_status  lamina::MotionStatus     latched, on change
//   in  <prefix>/robot/program        lamina::MotionProgram    command
//   in  <prefix>/operator/command     lamina::OperatorCommand  command (EXECUTE, POWER_ON,
//                                      POWER_OFF, UNLOCK_PROTECTIVE_STOP)
//   in  <prefix>/safety/stop          lamina::StopCommand      safety (keyed by channel)
//
// Parameters: topic_prefix, version (series hint for the deadline, default 5.11), host (IPv4,
// default 127.0.0.1), interface (rtde from 3.5, realtime before), rtde_port (30004),
// rtde_frequency_hz (0: the controller's rate), rt_port (30003), script_port (rtde: 30002;
// realtime: = rt_port, the stream's socket),
// dashboard_port (29999), stall_timeout_ms (200), backoff_initial_ms (50), backoff_max_ms
// (2000), connect_timeout_ms (500), dashboard_timeout_ms (1000), stop_deceleration_m_s2 (3.0),
// realtime_priority (70, SCHED_FIFO; 0: normal scheduling), waypoint_tolerance_mm (0.2),
// program_start_timeout_ms (1500), timing_out (JSON with the receive -> publish latency
// percentiles, written at stop). Meanings and ranges: README.md.
#pragma once

#include <string>

#include "lamina/core/registry.hpp"

namespace lamina {
class GrindingPath;
class MotionProgram;
}  // namespace lamina

namespace lamina::ur5 {

void register_components(core::ComponentRegistry& registry);

// The MotionProgram for a verified grinding path (script from urscript::generate_program with
// the TCP offset of the tool calibration, in mm, and the tool pointing along -N_d).
// Throws urscript::ScriptError when the path is not verified or not convertible.
lamina::MotionProgram make_motion_program(const lamina::GrindingPath& path,
                                          const std::string& program_id, double tcp_offset_x_mm,
                                          double tcp_offset_y_mm, double tcp_offset_z_mm,
                                          double acceleration_m_s2 = 0.5);

}  // namespace lamina::ur5
