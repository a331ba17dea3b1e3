// One whole bench run as the benchmarks start it: the UR5 and NDI simulators as processes, the
// components of apps/compositions/bench.yaml (composed, or one process per component) with
// nothing changed but the simulators' addresses, and the console's tools (`lamina operator
// ...`, `lamina echo`) as child processes of this executable. The scene (phantom, the
// simulators' shared world, a box) is made once by make_scene and shared by the runs, and so is
// the robot's registration: one touch registration at the start, as a lab registers in the
// morning, recorded as the robot's base marker; every run registers from that record. Nothing
// in a run is handed the world's truth.
#pragma once

#include <atomic>
#include <chrono>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "lamina/core/child_process.hpp"

namespace lamina::bench {

struct WholeRunScene {
  std::string dir;
  std::string volume, ndi_scene, world, box;
  // The base marker record of the lab's touch registration (register_robot_by_touch); empty
  // until then.
  std::string robot_record;
};

// `lamina phantom`, scripts/lib/bench_scene.py (the tracker's 0.25 mm noise) and a box of
// 2 * box_half_mm across around the phantom's; throws core::RuntimeFailure naming the log.
WholeRunScene make_scene(const std::string& dir, double box_half_mm);

struct WholeRunOptions {
  bool split = false;
  std::string ur_interface = "rtde";
  std::string record;  // composed only: `lamina run --record FILE`
};

// The lab's touch registration on `scene` (a composed run in scene.dir/lab_registration: the
// probe calibrated, the planner's tour, the probe touching the burr); sets scene.robot_record.
// Throws core::RuntimeFailure naming the log when it is refused or fails.
void register_robot_by_touch(WholeRunScene& scene, int domain, const std::string& ur_interface);

class WholeRun {
 public:
  // Starts the simulators and the components in `dir`; ok() says whether they came up.
  WholeRun(const WholeRunScene& scene, const std::string& dir, int domain,
           const WholeRunOptions& options);
  ~WholeRun();
  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }

  // The console's tools; each returns its exit code (-1: timed out).
  int calibrate_probe();  // `lamina operator calibrate M_P` (6 s)
  int register_robot();   // `lamina operator register-robot --rearm 2`
  // Until the registration component publishes a Registration valid for the robot (from the
  // base marker record, ~1 s of frames after start), as the surgeon waits for the console's
  // registration row before placing the box; 0 when it did within 60 s.
  int wait_registered();
  int send_box();
  std::string wait_plan_hash();  // the verified plan's hash, empty when none within 90 s
  int rearm();
  int execute(const std::string& plan_hash);  // 0: completed
  // The first STOP a monitor logged after it was last armed (empty: none).
  std::string first_stop_after_armed() const;
  // SIGHUP to the UR5 simulator: the bone as it was before any grinding.
  void restore_bone();
  // Process id and name of every process of the run (simulators and components).
  std::vector<std::pair<std::string, pid_t>> processes() const;
  // Stops the components (SIGTERM, in order), then the simulators.
  void stop();
  const std::string& dir() const { return dir_; }

 private:
  int tool(std::vector<std::string> args, const std::string& log,
           std::chrono::milliseconds timeout);
  std::string exe_, dir_, domain_, box_;
  std::optional<core::ChildProcess> ur5_, ndi_;
  std::vector<std::pair<std::string, core::ChildProcess>> components_;
  std::string error_;
  bool stopped_ = false;
};

std::string read_text(const std::string& path);

// The safety monitors' "check loop lateness at stop" lines in the logs of a run's folder (each
// monitor logs its check loop's scheduling histogram when it stops), "[monitor] ..." each.
std::vector<std::string> monitor_lateness(const std::string& run_dir);

// Throws core::InvalidArgument unless `name` is rtde or realtime (the adapter's interfaces).
void check_ur_interface(const std::string& name);

// The rule of a monitor's STOP line ("STOP [R4_marker_missing] ..." -> "R4_marker_missing"),
// or the whole line when it names none.
std::string stop_rule(const std::string& stop_line);

// `count` threads spinning at normal priority (load beside a run) until stop() or destruction.
class BusyLoops {
 public:
  explicit BusyLoops(int count);
  ~BusyLoops() { stop(); }
  BusyLoops(const BusyLoops&) = delete;
  BusyLoops& operator=(const BusyLoops&) = delete;
  void stop();

 private:
  std::atomic<bool> spinning_{true};
  std::vector<std::thread> threads_;
};

}  // namespace lamina::bench
