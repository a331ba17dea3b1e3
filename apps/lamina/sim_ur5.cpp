// `lamina sim ur5`: the CLI binding of verbs::run_sim_ur5.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "lamina/verbs/sim_ur5.hpp"
#include "sim.hpp"

namespace lamina::app {

void add_sim_ur5_command(CLI::App& simc, Action& action) {
  auto c = std::make_shared<verbs::SimUr5Options>();
  auto* ur5 = simc.add_subcommand(
      "ur5", "UR5 controller: RTDE 30004, real-time 30003, script 30002/30003, dashboard 29999");
  ur5->add_option("--version", c->version,
                  "controller software version: 3.x (CB3, 125 Hz) or 5.x (e-Series, 500 Hz)");
  ur5->add_option("--host", c->host, "loopback address to bind");
  ur5->add_option("--port-base", c->port_base,
                  "dashboard = B, secondary = B+3, real-time = B+4, RTDE = B+5 (0: all ephemeral)")
      ->check(CLI::Range(0, 65530));
  ur5->add_option("--rt-port", c->rt_port, "real-time port (0: ephemeral)")
      ->check(CLI::Range(0, 65535));
  ur5->add_option("--rtde-port", c->rtde_port, "RTDE port (0: ephemeral)")
      ->check(CLI::Range(0, 65535));
  ur5->add_option("--rtde-max-protocol", c->rtde_max_protocol,
                  "highest RTDE protocol served (1: an older controller that refuses 2)")
      ->check(CLI::Range(1, 2));
  ur5->add_option("--rtde-unavailable", c->rtde_unavailable,
                  "fault: answer NOT_FOUND for this RTDE output field (repeatable)");
  ur5->add_option("--secondary-port", c->secondary_port, "secondary (script) port")
      ->check(CLI::Range(0, 65535));
  ur5->add_option("--dashboard-port", c->dashboard_port, "dashboard port")
      ->check(CLI::Range(0, 65535));
  ur5->add_flag("--start-running", c->start_running,
                "start powered with brakes released (default: POWER_OFF)");
  ur5->add_flag("--phantom", c->phantom, "grind the analytic lumbar phantom");
  ur5->add_option("--phantom-spacing-mm", c->phantom_spacing_mm, "phantom voxel spacing")
      ->check(CLI::Range(0.1, 2.0));
  ur5->add_option("--volume", c->volume_path,
                  "grind this volume (NRRD, NIfTI, MetaImage, DICOM folder)");
  ur5->add_option("--save-volume", c->save_volume, "write the remaining bone here at exit");
  ur5->add_option("--T-robot-image", c->T_robot_image_mm,
                  "16 numbers, row-major T_robot_image in mm (default in README)");
  ur5->add_option("--world", c->world,
                  "the shared world JSON: the true bit on the flange (the cut follows it, "
                  "whatever TCP a program sets) and T_robot_image");
  ur5->add_option("--burr-radius-mm", c->burr_radius_mm, "burr ball radius r_b")
      ->check(CLI::Range(0.1, 10.0));
  ur5->add_option("--bone-threshold-hu", c->bone_threshold_hu, "voxels above this are bone");
  ur5->add_option("--force-gain", c->force_gain_n_per_mg_s, "k_f in N per (mg/s) removed")
      ->check(CLI::Range(0.0, 1000.0));
  ur5->add_option("--pstop-force-n", c->pstop_force_n,
                  "protective stop above this force (0: never)");
  ur5->add_option("--duration-s", c->duration_s, "stop after this long (0: until SIGINT/SIGTERM)");
  ur5->add_option("--drop-every-s", c->drop_every_s,
                  "fault: drop the RTDE, real-time and script connections periodically");
  ur5->add_option("--drop-refuse-ms", c->drop_refuse_ms,
                  "fault: refuse reconnects this long after a drop");
  ur5->add_option("--stall-at-s", c->stall_at_s, "fault: stop streaming at this time ...");
  ur5->add_option("--stall-for-ms", c->stall_for_ms, "... for this long");
  ur5->add_option("--corrupt-every-s", c->corrupt_every_s,
                  "fault: corrupt one packet periodically");
  ur5->add_option("--reply-delay-ms", c->reply_delay_ms, "fault: delay every dashboard reply");
  ur5->add_option("--rt-priority", c->rt_priority,
                  "SCHED_FIFO priority of the 500/125 Hz tick thread (0: normal scheduling)")
      ->check(CLI::Range(0, 99));
  ur5->add_option("--spin-us", c->spin_us,
                  "wake this long before each cycle's deadline and spin to it (0: sleep only)")
      ->check(CLI::Range(0, 1000));
  ur5->add_flag("--no-mlock", c->no_mlock, "do not lock the process memory (mlockall)");
  ur5->add_option("--usr1-stall-ms", c->usr1_stall_ms,
                  "fault: on SIGUSR1 send no real-time packet or RTDE package for this long");
  ur5->add_option(
      "--usr1-corrupt", c->usr1_corrupt,
      "fault: on SIGUSR1 corrupt this many cycles' packets, 30003 and RTDE (NaN doubles)");
  ur5->add_flag("--usr1-implausible-speed", c->usr1_implausible_speed,
                "fault: on SIGUSR1 the next cycle reports a TCP speed of 50 m/s (30003 and RTDE)");
  ur5->add_option("--usr1-push-n", c->usr1_push_n,
                  "fault: on SIGUSR1 push the tool with this force (N, a hard inclusion)")
      ->check(CLI::Range(0.0, 2000.0));
  ur5->add_option("--usr1-push-ms", c->usr1_push_ms, "how long the push lasts (ms)")
      ->check(CLI::Range(1, 60000));
  ur5->add_option("--usr1-push-ramp-ms", c->usr1_push_ramp_ms,
                  "the push rises linearly from 0 over this long (0: a step)")
      ->check(CLI::Range(0, 60000));
  ur5->add_flag("--verbose", c->verbose, "log textmsg and events to stderr");
  ur5->callback(
      [&action, c] { action = [c] { return verbs::run_sim_ur5(*c, std::cout, std::cerr); }; });
}

}  // namespace lamina::app
