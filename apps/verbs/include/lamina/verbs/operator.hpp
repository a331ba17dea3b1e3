// `lamina operator box|execute|rearm|calibrate|power-on|power-off|unlock|stop`: what the surgeon's
// console sends, from a terminal (apps/tools/operator).
#pragma once

#include <ostream>
#include <string>

namespace lamina::verbs {

struct OperatorOptions {
  // box | execute | rearm | calibrate | speed | power-on | power-off | unlock | stop
  std::string command;
  int domain = -1;  // -1: $LAMINA_DOMAIN, else 0
  std::string profile = "loopback";
  double timeout_s = 30;  // to wait for the system
  std::string operator_id = "console";
  bool quiet = false;
  // box
  std::string box;  // box JSON (docs/BOX_FORMAT.md)
  unsigned revision = 1;
  // execute
  std::string plan_hash;   // empty: the latest verified plan
  std::string status_out;  // the final MotionStatus as JSON
  bool follow = true;      // follow the motion to its end
  // rearm
  int monitors = 1;  // safety monitors that must answer armed
  // calibrate
  std::string tool_id;     // the tool pivoted (the registration component's probe_tools)
  double duration_s = 15;  // how long it is pivoted
  // speed
  double speed_percent = 100;  // the surgeon's speed override, 0-100 % of the planned speeds
  // register-robot: how long the registration component collects touches at most (the tour
  // usually ends sooner; it solves then)
  double registration_duration_s = 120;
  int rearm_before_tour = 0;  // re-arm this many safety monitors once the tour is planned
};

// 0 done (execute: the motion completed; calibrate: accepted); 1 the system answered "no" (refused,
// stopped, fault, timeout); 2 bad input.
int run_operator(const OperatorOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::verbs
