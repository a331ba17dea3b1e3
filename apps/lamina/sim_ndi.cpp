// `lamina sim ndi`: the CLI binding of verbs::run_sim_ndi.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "lamina/verbs/sim_ndi.hpp"
#include "sim.hpp"

namespace lamina::app {

void add_sim_ndi_command(CLI::App& sim, Action& action) {
  auto o = std::make_shared<verbs::SimNdiOptions>();
  auto* cmd =
      sim.add_subcommand("ndi", "NDI Polaris/Vega tracker (Combined API) over a pty or TCP");
  cmd->add_option("--scene", o->scene,
                  "scene JSON (tools, motion, noise, rate); default: M_B, M_R, pivoting M_P")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--tcp", o->tcp, "serve TCP on 127.0.0.1 (Vega) instead of a pseudo-terminal");
  cmd->add_option("--port", o->port, "TCP port (0: ephemeral; default 8765)")
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--link", o->link,
                  "pty: create this symlink to the device (stable across restarts)");
  cmd->add_option("--model", o->model, "vicra (20 Hz) | spectra (60 Hz) | vega (60 Hz)");
  cmd->add_option("--rate", o->rate_hz, "frame rate in Hz (overrides the model)")
      ->check(CLI::Range(1.0, 400.0));
  cmd->add_option("--noise-mm", o->noise_mm, "3D RMS position noise in mm (default 0.25)")
      ->check(CLI::Range(0.0, 10.0));
  cmd->add_option("--seed", o->seed, "noise seed");
  cmd->add_option("--duration", o->duration_s,
                  "stop after this many seconds (default: until SIGTERM)");
  cmd->add_option("--crc-error-rate", o->crc_error, "probability of a corrupted tracking reply")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--truncate-rate", o->truncate, "probability of a truncated tracking reply")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--silence-rate", o->silence, "probability of no reply to a tracking command")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--garbage-rate", o->garbage,
                  "probability of garbage bytes before a tracking reply")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_flag("--no-break-detect", o->no_break,
                "pty: ignore the host's break (it then never sees RESET)");
  cmd->add_flag("--no-wire-time", o->no_wire_time,
                "pty: do not delay replies by their serial wire time");
  cmd->add_option("--usr1-hide", o->usr1_hide,
                  "fault: on SIGUSR1 this tool goes MISSING (occluded) for good");
  cmd->add_option("--usr1-shift-mm", o->usr1_shift,
                  "fault: on SIGUSR1 this tool moves: TOOL DX DY DZ (mm, camera frame)")
      ->expected(4);
  cmd->add_option("--world", o->world,
                  "the shared world JSON (robot base in the camera frame, the true bit): the "
                  "camera sees the arm, and touch_burr probes touch its burr");
  cmd->add_option("--touch-off", o->touch_off,
                  "fault: touch number K of a touch_burr probe lands D mm beside the burr (K D)")
      ->expected(2);
  cmd->add_option("--robot-rt-port", o->robot_rt_port,
                  "the UR5 simulator's real-time port (30003) to watch the arm on (with --world)");
  cmd->callback(
      [&action, o] { action = [o] { return verbs::run_sim_ndi(*o, std::cout, std::cerr); }; });
}

}  // namespace lamina::app
