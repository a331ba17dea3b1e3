// `lamina sim ndi`: the NDI tracker simulator (components/ndi_adapter/sim) over a pseudo-terminal
// (prints the device path) or TCP on 127.0.0.1. Runs until SIGINT/SIGTERM or the duration.
// SIGUSR1 applies the usr1_hide / usr1_shift faults at that moment (the fault-injection suite's
// trigger).
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace lamina::verbs {

struct SimNdiOptions {
  std::string scene;       // scene JSON; empty: M_B, M_R and a pivoting M_P
  bool tcp = false;        // serve TCP on 127.0.0.1 (Vega) instead of a pseudo-terminal
  int port = 8765;         // TCP port (0: ephemeral)
  std::string link;        // pty: a symlink to the device (stable across restarts)
  std::string model;       // vicra | spectra | vega; empty: the scene's
  double rate_hz = 0;      // > 0: overrides the model's
  double noise_mm = -1;    // >= 0: 3-D RMS position noise
  std::uint64_t seed = 0;  // 0: the scene's
  double duration_s = 0;   // 0: until SIGINT/SIGTERM
  double crc_error = 0, truncate = 0, silence = 0, garbage = 0;  // fault probabilities per reply
  bool no_break = false;                                         // pty: ignore the host's break
  bool no_wire_time = false;            // pty: no serial wire time on replies
  std::string usr1_hide;                // tool id that goes MISSING on SIGUSR1
  std::vector<std::string> usr1_shift;  // TOOL DX DY DZ (mm, camera frame) applied on SIGUSR1
  // The shared world (sim_world.hpp) and the UR5 simulator's real-time port: the camera sees the
  // arm, and touch_burr tools touch its burr. Both or neither.
  std::string world;
  int robot_rt_port = 0;
  // fault: touch number K of every touch_burr probe lands D mm beside the burr ("K D")
  std::vector<double> touch_off;
  std::string robot_host = "127.0.0.1";
};

// 0 served and stopped; 1 the server could not start; bad options throw core::Error.
int run_sim_ndi(const SimNdiOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::verbs
