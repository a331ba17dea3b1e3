// `lamina sim ndi`: the NDI tracker simulator over a pseudo-terminal (prints the device path)
// or TCP on 127.0.0.1. Runs until SIGINT/SIGTERM or --duration. SIGUSR1 applies the
// --usr1-hide / --usr1-shift-mm faults at that moment (the fault-injection suite's trigger).
#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <thread>

#include "commands.hpp"
#include "lamina/core/errors.hpp"
#include "ndi_sim.hpp"

namespace lamina::app {

namespace {
struct SimNdiOptions {
  std::string scene;
  bool tcp = false;
  int port = 8765;
  std::string link;
  std::string model;
  double rate_hz = 0;
  double noise_mm = -1;
  uint64_t seed = 0;
  double duration_s = 0;
  double crc_error = 0, truncate = 0, silence = 0, garbage = 0;
  bool no_break = false;
  bool no_wire_time = false;
  std::string usr1_hide;                // tool id
  std::vector<std::string> usr1_shift;  // tool id, dx, dy, dz (mm, camera frame)
};

int run_sim_ndi(const SimNdiOptions& o) {
  sigset_t signals = block_stop_signals();
  sigaddset(&signals, SIGUSR1);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  if (!o.usr1_shift.empty() && o.usr1_shift.size() != 4)
    throw core::Error("--usr1-shift-mm takes TOOL DX DY DZ");

  sim::ndi::Scene scene;
  try {
    scene = o.scene.empty() ? sim::ndi::default_scene() : sim::ndi::load_scene(o.scene);
  } catch (const std::exception& e) {
    throw core::Error(e.what());
  }
  if (!o.model.empty()) {
    if (o.model != "vicra" && o.model != "spectra" && o.model != "vega")
      throw core::Error("--model must be vicra, spectra or vega");
    scene.model = o.model;
    scene.rate_hz = o.model == "vicra" ? 20 : 60;
  }
  if (o.rate_hz > 0) scene.rate_hz = o.rate_hz;
  scene.frame_increment = static_cast<uint32_t>(std::max(1.0, std::round(60.0 / scene.rate_hz)));
  if (o.noise_mm >= 0) scene.noise_mm_rms = o.noise_mm;
  if (o.seed) scene.seed = o.seed;
  sim::ndi::Faults faults;
  faults.crc_error = o.crc_error;
  faults.truncate = o.truncate;
  faults.silence = o.silence;
  faults.garbage = o.garbage;
  sim::ndi::Device device(scene, faults);
  sim::ndi::ServerOptions so;
  so.tcp = o.tcp;
  so.port = o.port;
  so.link_path = o.link;
  so.detect_break = !o.no_break;
  so.model_wire_time = !o.no_wire_time;
  sim::ndi::Server server(device, so);
  try {
    server.start();
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  if (o.tcp) {
    std::cout << "ndi sim: tcp " << server.endpoint() << std::endl;
  } else {
    std::cout << "ndi sim: serial " << server.pty_path()
              << (o.link.empty() ? "" : " (link " + o.link + ")") << std::endl;
  }
  std::cout << "ndi sim: model " << scene.model << ", " << scene.rate_hz << " Hz, noise "
            << scene.noise_mm_rms << " mm RMS, " << scene.tools.size() << " scene tool(s)"
            << std::endl;

  std::thread waiter([signals, &device, &o] {
    int sig = 0;
    while (sigwait(&signals, &sig) == 0 && sig == SIGUSR1) {
      if (!o.usr1_hide.empty()) device.hide_tool(o.usr1_hide, true);
      if (o.usr1_shift.size() == 4) {
        device.shift_tool(o.usr1_shift[0],
                          Eigen::Vector3d(std::stod(o.usr1_shift[1]), std::stod(o.usr1_shift[2]),
                                          std::stod(o.usr1_shift[3])));
      }
      std::cout << "ndi sim: SIGUSR1 fault applied" << std::endl;
    }
  });
  if (o.duration_s > 0) {
    waiter.detach();
    std::this_thread::sleep_for(std::chrono::duration<double>(o.duration_s));
  } else {
    waiter.join();
  }
  server.stop();
  std::cout << "ndi sim: " << server.commands() << " command(s) served" << std::endl;
  return 0;
}
}  // namespace

void add_sim_ndi_command(CLI::App& app, Action& action) {
  // `sim` may already exist (other simulators add theirs); share it.
  CLI::App* sim = nullptr;
  try {
    sim = app.get_subcommand("sim");
  } catch (const CLI::OptionNotFound&) {
    sim = app.add_subcommand("sim", "Device simulators speaking the real protocols");
    sim->require_subcommand(1);
  }
  auto o = std::make_shared<SimNdiOptions>();
  auto* cmd =
      sim->add_subcommand("ndi", "NDI Polaris/Vega tracker (Combined API) over a pty or TCP");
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
  cmd->callback([&action, o] { action = [o] { return run_sim_ndi(*o); }; });
}

}  // namespace lamina::app
