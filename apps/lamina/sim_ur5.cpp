// `lamina sim ur5`: the UR5 controller simulator (components/ur5_adapter/sim) as a process, for the
// demo and for tests that start real binaries. Prints one JSON line with the bound ports when
// ready, and a JSON summary when it ends (SIGINT/SIGTERM or --duration-s). SIGUSR1 applies the
// --usr1-stall-ms / --usr1-corrupt faults at that moment (the fault-injection suite's trigger).
#include <signal.h>
#include <time.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/volume/volume_io.hpp"
#include "ur5_simulator.hpp"

namespace lamina::app {

namespace {

struct SimCli {
  std::string version = "5.11";
  std::string host = "127.0.0.1";
  int port_base = -1;
  int rt_port = 30003, secondary_port = 30002, dashboard_port = 29999;
  bool start_running = false;
  bool phantom = false;
  double phantom_spacing_mm = 0.5;
  std::string volume_path;
  std::string save_volume;
  std::vector<double> T_robot_image;
  double burr_radius_mm = 1.5;
  double bone_threshold_hu = 150.0;
  double force_gain = 1.0;
  double pstop_force_n = 150.0;
  double duration_s = 0;
  double drop_every_s = 0;
  int drop_refuse_ms = 0;
  double stall_at_s = -1;
  int stall_for_ms = 0;
  double corrupt_every_s = 0;
  int reply_delay_ms = 0;
  int rt_priority = 80;  // the tick thread's SCHED_FIFO priority (0: normal scheduling)
  int spin_us = 200;     // measured: removes most of this VM's wake-up latency (docs/BENCHMARKS.md)
  bool no_mlock = false;
  int usr1_stall_ms = 0;
  int usr1_corrupt = 0;
  bool verbose = false;
};

double now_s() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + ts.tv_nsec * 1e-9;
}

int run_sim(const SimCli& c) {
  sim::ur5::SimOptions o;
  o.version = c.version;
  if (c.host.rfind("127.", 0) != 0) {
    std::cerr << "error: --host must be a loopback address (127.x.x.x), got '" << c.host << "'\n";
    return 2;
  }
  o.host = c.host;
  if (c.port_base >= 0) {
    o.dashboard_port = static_cast<std::uint16_t>(c.port_base);
    o.secondary_port = static_cast<std::uint16_t>(c.port_base == 0 ? 0 : c.port_base + 3);
    o.rt_port = static_cast<std::uint16_t>(c.port_base == 0 ? 0 : c.port_base + 4);
  } else {
    o.rt_port = static_cast<std::uint16_t>(c.rt_port);
    o.secondary_port = static_cast<std::uint16_t>(c.secondary_port);
    o.dashboard_port = static_cast<std::uint16_t>(c.dashboard_port);
  }
  o.start_running = c.start_running;
  o.verbose = c.verbose;
  o.protective_stop_force_n = c.pstop_force_n;
  o.grinding.burr_radius_mm = c.burr_radius_mm;
  o.grinding.bone_threshold_hu = c.bone_threshold_hu;
  o.grinding.force_gain_n_per_mg_s = c.force_gain;
  o.T_robot_image_mm = sim::ur5::default_T_robot_image_mm();
  if (!c.T_robot_image.empty()) {
    if (c.T_robot_image.size() != 16) {
      std::cerr << "error: --T-robot-image needs 16 numbers (row-major 4x4, mm)\n";
      return 2;
    }
    for (int i = 0; i < 16; ++i)
      o.T_robot_image_mm(i / 4, i % 4) = c.T_robot_image[static_cast<std::size_t>(i)];
  }
  // Checked before anything starts: a wrong path found at exit would lose the whole run.
  if (!c.save_volume.empty()) {
    if (c.volume_path.empty() && !c.phantom) {
      std::cerr << "error: --save-volume needs --phantom or --volume\n";
      return 2;
    }
    try {
      volume::format_from_path(c.save_volume);
    } catch (const std::exception& e) {
      std::cerr << "error: --save-volume: " << e.what() << "\n";
      return 2;
    }
    const auto parent = std::filesystem::absolute(c.save_volume).parent_path();
    if (!std::filesystem::is_directory(parent)) {
      std::cerr << "error: --save-volume: folder " << parent.string() << " does not exist\n";
      return 2;
    }
  }
  o.realtime_priority = c.rt_priority;
  o.spin_us = c.spin_us;
  if (!c.volume_path.empty()) {
    o.volume = std::make_shared<imaging::Volume>(volume::load_volume(c.volume_path));
  } else if (c.phantom) {
    imaging::PhantomOptions po;
    po.spacing_mm = Eigen::Vector3d::Constant(c.phantom_spacing_mm);
    o.volume = std::make_shared<imaging::Volume>(imaging::generate_phantom(po));
  }
  std::unique_ptr<sim::ur5::Ur5Simulator> simulator;
  try {
    simulator = std::make_unique<sim::ur5::Ur5Simulator>(o);
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  // Locked memory and SCHED_FIFO are what a controller loop wants; without the privileges the
  // simulator still runs, and says so here rather than failing or staying silent.
  bool memory_locked = false;
  if (!c.no_mlock) {
    std::string why;
    memory_locked = sim::ur5::lock_process_memory(&why);
    if (!memory_locked)
      std::cerr << "sim ur5: mlockall not permitted (" << why << "); memory may page-fault\n";
  }
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGUSR1);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);  // before the simulator's threads exist
  simulator->start();
  const auto rt_status = simulator->realtime();
  if (rt_status.requested_fifo && !rt_status.fifo) {
    std::cerr << "sim ur5: SCHED_FIFO " << c.rt_priority
              << " not permitted; the tick thread runs with normal scheduling\n";
  }
  std::cout << nlohmann::json{{"rt_port", simulator->rt_port()},
                              {"sched_fifo", rt_status.fifo},
                              {"grinding_sched_fifo", rt_status.grinding_fifo},
                              {"mlockall", memory_locked},
                              {"spin_us", rt_status.spin_us},
                              {"secondary_port", simulator->secondary_port()},
                              {"dashboard_port", simulator->dashboard_port()},
                              {"version", simulator->version().to_string()},
                              {"packet_size", simulator->packet_size()},
                              {"period_s", simulator->period_s()}}
                   .dump()
            << std::endl;
  const double t0 = now_s();
  double next_drop = c.drop_every_s > 0 ? t0 + c.drop_every_s : -1;
  double next_corrupt = c.corrupt_every_s > 0 ? t0 + c.corrupt_every_s : -1;
  bool stalled = false;
  if (c.reply_delay_ms > 0)
    simulator->set_dashboard_reply_delay(std::chrono::milliseconds(c.reply_delay_ms));
  for (;;) {
    const timespec wait{0, 50000000};
    const int sig = sigtimedwait(&set, nullptr, &wait);
    if (sig == SIGUSR1) {
      if (c.usr1_stall_ms > 0) simulator->stall_stream(std::chrono::milliseconds(c.usr1_stall_ms));
      if (c.usr1_corrupt > 0) simulator->corrupt_next_packets(c.usr1_corrupt);
      std::cerr << "sim ur5: SIGUSR1 fault applied" << std::endl;
    } else if (sig > 0) {
      break;
    }
    const double t = now_s();
    if (c.duration_s > 0 && t - t0 >= c.duration_s) break;
    if (next_drop > 0 && t >= next_drop) {
      simulator->drop_connections(std::chrono::milliseconds(c.drop_refuse_ms));
      next_drop += c.drop_every_s;
    }
    if (next_corrupt > 0 && t >= next_corrupt) {
      simulator->corrupt_next_packets(1);
      next_corrupt += c.corrupt_every_s;
    }
    if (!stalled && c.stall_at_s >= 0 && t - t0 >= c.stall_at_s) {
      simulator->stall_stream(std::chrono::milliseconds(c.stall_for_ms));
      stalled = true;
    }
  }
  simulator->stop();  // the grinding thread has finished every cycle run
  const auto snap = simulator->snapshot();
  int rc = 0;
  if (!c.save_volume.empty()) {
    try {
      if (auto v = simulator->remaining_volume()) volume::save_volume(*v, c.save_volume);
    } catch (const std::exception& e) {
      std::cerr << "error: --save-volume: " << e.what() << "\n";
      rc = 1;
    }
  }
  std::cout << nlohmann::json{{"packets_sent", snap.packets_sent},
                              {"programs_received", snap.programs_received},
                              {"programs_rejected", snap.programs_rejected},
                              {"stopl_received", snap.stopl_received},
                              {"removed_voxels", snap.removed_voxels},
                              {"removed_mass_mg", snap.removed_mass_mg},
                              {"grinding_overruns", snap.grinding_overruns},
                              {"grinding_tick_cycles", snap.grinding_tick_cycles},
                              {"grinding_late_reports", snap.grinding_late_reports},
                              {"grinding_max_lag_cycles", snap.grinding_max_lag_cycles},
                              {"controller_time_s", snap.controller_time_s}}
                   .dump()
            << std::endl;
  return rc;
}

}  // namespace

void add_sim_command(CLI::App& app, Action& action) {
  auto* simc =
      app.add_subcommand("sim", "Device simulators speaking the real protocols (127.0.0.1 only)");
  simc->require_subcommand(1);
  auto c = std::make_shared<SimCli>();
  auto* ur5 = simc->add_subcommand(
      "ur5", "UR5 controller: real-time 30003, script 30002/30003, dashboard 29999");
  ur5->add_option("--version", c->version,
                  "controller software version: 3.x (CB3, 125 Hz) or 5.x (e-Series, 500 Hz)");
  ur5->add_option("--host", c->host, "loopback address to bind");
  ur5->add_option("--port-base", c->port_base,
                  "dashboard = B, secondary = B+3, real-time = B+4 (0: all ephemeral)")
      ->check(CLI::Range(0, 65531));
  ur5->add_option("--rt-port", c->rt_port, "real-time port (0: ephemeral)")
      ->check(CLI::Range(0, 65535));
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
  ur5->add_option("--T-robot-image", c->T_robot_image,
                  "16 numbers, row-major T_robot_image in mm (default in README)");
  ur5->add_option("--burr-radius-mm", c->burr_radius_mm, "burr ball radius r_b")
      ->check(CLI::Range(0.1, 10.0));
  ur5->add_option("--bone-threshold-hu", c->bone_threshold_hu, "voxels above this are bone");
  ur5->add_option("--force-gain", c->force_gain, "k_f in N per (mg/s) removed")
      ->check(CLI::Range(0.0, 1000.0));
  ur5->add_option("--pstop-force-n", c->pstop_force_n,
                  "protective stop above this force (0: never)");
  ur5->add_option("--duration-s", c->duration_s, "stop after this long (0: until SIGINT/SIGTERM)");
  ur5->add_option("--drop-every-s", c->drop_every_s,
                  "fault: drop the real-time/script connections periodically");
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
                  "fault: on SIGUSR1 send no real-time packet for this long");
  ur5->add_option("--usr1-corrupt", c->usr1_corrupt,
                  "fault: on SIGUSR1 corrupt this many real-time packets (NaN doubles)");
  ur5->add_flag("--verbose", c->verbose, "log textmsg and events to stderr");
  ur5->callback([&action, c] { action = [c] { return run_sim(*c); }; });
}

}  // namespace lamina::app
