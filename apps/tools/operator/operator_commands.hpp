// `lamina operator ...`: what the surgeon's console sends, from a terminal: the bounding box,
// EXECUTE of the verified plan, re-arm, power, stop, a tool's pivot calibration. Each command joins
// the domain, waits until the readers it addresses have matched (a command sent before that is
// lost: the command profile is volatile by design), sends, waits for the acknowledgement and, where
// asked, follows the result (MotionStatus, SafetyEvent) with progress on the terminal.
#pragma once

#include <ostream>
#include <string>

namespace lamina::tools {

struct OperatorOptions {
  int domain = -1;                   // -1: $LAMINA_DOMAIN, else 0
  std::string profile = "loopback";  // participant profile of qos/lamina.xml (lan: across PCs)
  double timeout_s = 30;
  std::string operator_id = "console";
  bool quiet = false;
  int monitors = 1;           // rearm: safety monitors that must report armed
  int rearm_before_tour = 0;  // register-robot, correct-offset: re-arm this many monitors once
                              // the tour (the approach) is planned
};

// Progress and refusals go to `err`, results to `out`. Exit codes: 0 done (EXECUTE: the motion
// completed), 1 the system answered "no" (refused, stopped, fault, timeout waiting for it); bad
// input throws core::Error (exit 2).
int operator_send_box(const OperatorOptions& o, const std::string& box_json_path, unsigned revision,
                      std::ostream& err);
// Waits for a verified GrindingPath (or the one with `plan_hash`), sends EXECUTE with its hash
// and follows MotionStatus until COMPLETED (0), STOPPED or FAULT (1). `status_out`: the final
// MotionStatus and the plan hash as JSON.
int operator_execute(const OperatorOptions& o, const std::string& plan_hash, std::ostream& err,
                     const std::string& status_out, bool follow);
// Sends OPERATOR_REARM until `o.monitors` safety monitors report armed on lamina/safety/status
// (re-sent every 0.5 s: a monitor whose discovery of this console is still one-sided misses a
// command), prints each monitor's state; 1 with the reasons of those still not armed at the
// timeout.
int operator_rearm(const OperatorOptions& o, std::ostream& out, std::ostream& err);
// Sends OPERATOR_CALIBRATE_TOOL for `tool_id` and waits for the registration component's
// ToolCalibration answering it (`duration_s` of pivoting, then the solve); prints it as JSON on
// `out`; 0 accepted, 1 refused (the reason on `err`) or no answer.
int operator_calibrate(const OperatorOptions& o, const std::string& tool_id, double duration_s,
                       std::ostream& out, std::ostream& err);
// The robot registration (tracker to robot by probe touches): sends OPERATOR_REGISTER_ROBOT
// (the registration component collects for up to `duration_s`), waits for the planner's tour,
// EXECUTEs it and follows it to its end, then waits for the Registration answering the command
// and prints it as JSON on `out`; 0 valid, 1 refused (the reason on `err`), the tour stopped, or
// no answer.
int operator_register_robot(const OperatorOptions& o, double duration_s, std::ostream& out,
                            std::ostream& err);
// Offset correction by contact: sends OPERATOR_CORRECT_OFFSET, waits for the planner's approach
// (a guarded move down the current plan's start pair), EXECUTEs it and follows it until the
// ur5_adapter stops it at contact, then waits for the Registration answering the command (the
// correction applied, or the registration withdrawn as not trusted) and the verified plan under
// it; prints both as one JSON line on `out`; 0 corrected and re-planned, 1 refused or no answer.
int operator_correct_offset(const OperatorOptions& o, std::ostream& out, std::ostream& err);
// Sends OPERATOR_SET_SPEED_SLIDER (the surgeon's speed override, `fraction` of the planned
// speeds) and waits for the ur5_adapter's MotionStatus answering it: 0 set ("speed override N %"),
// 1 refused (the reason on `err`: outside [0, 1], or the adapter reads 30003, which has no
// slider) or no answer.
int operator_speed(const OperatorOptions& o, double fraction, std::ostream& err);
// `action`: power-on | power-off | unlock | stop.
int operator_simple(const OperatorOptions& o, const std::string& action, std::ostream& err);

}  // namespace lamina::tools
