// `lamina sim ur5`: the UR5 controller simulator (components/ur5_adapter/sim) as a process, for
// the demo and for tests that start real binaries. Prints one JSON line with the bound ports
// when ready, and a JSON summary when it ends (SIGINT/SIGTERM or the duration). SIGUSR1 applies
// the usr1_stall_ms / usr1_corrupt faults at that moment (the fault-injection suite's trigger);
// SIGHUP restores the bone to the volume at start (the soak grinds the same plan again).
#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace lamina::verbs {

struct SimUr5Options {
  std::string version = "5.11";    // 3.x (CB3, 125 Hz) or 5.x (e-Series, 500 Hz)
  std::string host = "127.0.0.1";  // a loopback address
  // >= 0: dashboard = B, secondary = B+3, real-time = B+4, RTDE = B+5 (0: ephemeral)
  int port_base = -1;
  int rt_port = 30003, secondary_port = 30002, dashboard_port = 29999, rtde_port = 30004;
  int rtde_max_protocol = 2;
  std::vector<std::string> rtde_unavailable;  // output fields answered NOT_FOUND
  bool start_running = false;                 // powered with brakes released (default: POWER_OFF)
  bool phantom = false;                       // grind the analytic lumbar phantom
  double phantom_spacing_mm = 0.5;
  std::string volume_path;               // grind this volume instead
  std::string save_volume;               // the remaining bone, written at exit
  std::vector<double> T_robot_image_mm;  // 16 numbers, row-major; empty: the simulator's default
  // The shared world (apps/verbs/src/sim_world.hpp): the true bit on the flange and the image's
  // place (T_robot_image from it); excludes T_robot_image_mm and burr_radius_mm.
  std::string world;
  double burr_radius_mm = 1.5;
  double bone_threshold_hu = 150.0;
  double force_gain_n_per_mg_s = 1.0;
  double pstop_force_n = 150.0;  // protective stop above this force (0: never)
  double duration_s = 0;         // 0: until SIGINT/SIGTERM
  // Faults
  double drop_every_s = 0;
  int drop_refuse_ms = 0;
  double stall_at_s = -1;
  int stall_for_ms = 0;
  double corrupt_every_s = 0;
  int reply_delay_ms = 0;
  int usr1_stall_ms = 0;
  int usr1_corrupt = 0;
  // SIGUSR1: the next cycle reports a TCP speed of 50 m/s (no arm moves so: bad input, R5).
  bool usr1_implausible_speed = false;
  double usr1_push_n = 0;  // SIGUSR1: this force on the tool along -z_R (a hard inclusion)
  int usr1_push_ms = 500;
  int usr1_push_ramp_ms = 0;  // the push rises linearly over this long (0: a step)
  // Real-time behaviour
  int rt_priority = 80;  // the tick thread's SCHED_FIFO priority (0: normal scheduling)
  int spin_us = 200;     // measured: removes most of this VM's wake-up latency (docs/BENCHMARKS.md)
  bool no_mlock = false;
  bool verbose = false;  // textmsg and events on `err`
};

// 0 ran and stopped; 1 the remaining volume could not be saved; bad options throw core::Error.
int run_sim_ur5(const SimUr5Options& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::verbs
