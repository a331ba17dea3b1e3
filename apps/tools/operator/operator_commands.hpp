// `lamina operator ...`: what the surgeon's console sends, from a terminal: the bounding box,
// EXECUTE of the verified plan, re-arm, power, stop. Each command joins the domain, waits until
// the readers it addresses have matched (a command sent before that is lost: the command
// profile is volatile by design), sends, waits for the acknowledgement and, where asked,
// follows the result (MotionStatus, SafetyEvent) with progress on the terminal.
#pragma once

#include <string>

namespace lamina::tools {

struct OperatorOptions {
  int domain = -1;  // -1: $LAMINA_DOMAIN, else 0
  double timeout_s = 30;
  std::string operator_id = "console";
  bool quiet = false;
};

// Exit codes: 0 done (EXECUTE: the motion completed), 1 the system answered "no" (refused,
// stopped, fault, timeout waiting for it), 2 bad input.
int operator_send_box(const OperatorOptions& o, const std::string& box_json_path, unsigned revision);
// Waits for a verified GrindingPath (or the one with `plan_hash`), sends EXECUTE with its hash
// and follows MotionStatus until COMPLETED (0), STOPPED or FAULT (1). `status_out`: the final
// MotionStatus and the plan hash as JSON.
int operator_execute(const OperatorOptions& o, const std::string& plan_hash, const std::string& status_out, bool follow);
int operator_simple(const OperatorOptions& o, const std::string& action);  // rearm | power-on | power-off | unlock | stop

}  // namespace lamina::tools
