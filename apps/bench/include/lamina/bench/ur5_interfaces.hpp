// `lamina bench ur5-interfaces`: the UR5 adapter over RTDE (30004) beside the real-time port
// (30003) in the same run, on the same simulator: (1) controller package sent -> RobotState at
// a subscriber in another process, (2) the stop chain from an implausible state at the
// controller to the stopl that comes back to it.
#pragma once

#include <ostream>
#include <string>

namespace lamina::bench {

struct Ur5InterfacesBenchOptions {
  double duration_s = 5.0;  // state latency, per interface and round
  int trials = 40;          // stop trials per interface and round
  int rounds = 2;           // rtde, realtime, rtde, realtime, ...: both see the same machine
  std::string version = "5.11";
  int domain = -1;
  // Internal: the child process (ur5_adapter on `interface` + safety_monitor).
  std::string role = "main";
  std::string prefix;
  std::string interface = "rtde";
  int rtde_port = 0, rt_port = 0, script_port = 0, dashboard_port = 0;
};

int run_bench_ur5_interfaces(const Ur5InterfacesBenchOptions& options, std::ostream& out,
                             std::ostream& err);

}  // namespace lamina::bench
