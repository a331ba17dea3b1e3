// A whole simulated grinding run for the fault-injection suite: the UR5 and NDI simulators and
// every component of apps/compositions/bench.yaml in its own `lamina run --only` process
// (the two safety monitors too), on a domain and in a folder of this test's own. The harness
// joins the domain (to re-arm, execute, forge messages and hear the SafetyEvents) and watches
// the arm as a second client on the simulator's real-time port: the arm "stands still" when
// the simulator itself reports no TCP speed and no program playing.
#pragma once

#include <Eigen/Core>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "process.hpp"

namespace lamina {
class GrindingPath;
class MotionProgram;
class SafetyEvent;
}  // namespace lamina

namespace lamina::faults {

// What the simulator streams, as a second real-time client sees it.
struct ArmSample {
  std::int64_t received_ns = 0;  // core::monotonic_ns() at the watcher
  double controller_time_s = 0;
  Eigen::Vector3d tcp_m = Eigen::Vector3d::Zero();
  double speed_m_s = 0;
  bool playing = false;
  int robot_mode = 0;
  int safety_mode = 0;
};

class ArmWatcher {
 public:
  ArmWatcher() = default;
  ~ArmWatcher();
  void start(std::uint16_t rt_port);
  void stop();
  std::vector<ArmSample> samples_since(std::int64_t since_ns) const;
  std::optional<ArmSample> latest() const;
  // received_ns - controller time for the least delayed packet in [since, until]: maps the
  // simulator's clock onto the harness's.
  std::optional<std::int64_t> clock_offset_ns(std::int64_t since_ns, std::int64_t until_ns) const;
  // Standstill: |v| < `speed_m_s` with no program playing for `hold` in a row, starting at
  // or after since_ns; returns the first sample of that run.
  std::optional<ArmSample> standstill_after(
      std::int64_t since_ns, double speed_m_s = 1e-4,
      std::chrono::milliseconds hold = std::chrono::milliseconds(20)) const;
  std::optional<ArmSample> wait_standstill(std::int64_t since_ns,
                                           std::chrono::milliseconds timeout) const;
  bool wait_moving(double speed_m_s, std::chrono::milliseconds timeout) const;
  bool connected() const { return connected_; }

 private:
  void run(std::uint16_t port);
  mutable std::mutex m_;
  std::vector<ArmSample> samples_;
  std::atomic<bool> running_{false};
  std::atomic<bool> connected_{false};
  std::thread thread_;
};

struct BenchConfig {
  std::vector<std::string> sets;  // extra --set for every component process
  std::vector<std::string> ur5_sim_args;
  std::vector<std::string> ndi_sim_args;
};

struct Harness;  // the test's own DDS participant (bench_run.cpp)

class BenchRun {
 public:
  static const std::vector<std::string>& component_names();

  BenchRun(const std::string& name, BenchConfig config);
  ~BenchRun();

  // Phantom, scene, simulators, components; the box from `lamina operator box`; waits for a
  // verified plan. Fails the test (gtest assertions) on the way.
  void start();
  // Re-arms both monitors, sends EXECUTE for the verified plan and waits until the arm moves.
  void arm_and_execute();

  // The processes (by component name, and "sim_ur5", "sim_ndi").
  core::ChildProcess& process(const std::string& name);
  void kill_hard(const std::string& name);
  // Restarts one component process with the same arguments.
  void restart(const std::string& name);
  void signal(const std::string& name, int sig);

  ArmWatcher& arm() { return arm_; }
  const std::string& dir() const { return dir_; }
  int domain() const { return domain_; }

  // The harness's view of the bus.
  std::optional<lamina::GrindingPath> plan() const;
  std::optional<lamina::MotionProgram> program() const;  // the planner's, as received
  void publish_program(const lamina::MotionProgram& p);
  void execute(const std::string& plan_hash);
  // The first SafetyEvent that stopped the arm (severity STOP / POWER_OFF) at or after since_ns
  // (harness receive time): rule and source.
  std::optional<std::pair<std::string, std::string>> first_stop_event_after(
      std::int64_t since_ns, std::chrono::milliseconds timeout) const;
  std::vector<std::string> event_lines() const;
  // Waits until the simulator has started waypoint `index` of the program executed last (its
  // textmsg log, from the last EXECUTE on).
  bool wait_waypoint(int index, std::chrono::milliseconds timeout) const;
  // Stamps the SafetyEvents received so far (call right before a fault: later ones are after it).
  void stamp_events();
  // Controller times (s) of the stopl and dashboard stops the simulator logged (--verbose).
  std::vector<double> sim_stop_times_s() const;
  // The floor height under a tip position (mm, R): the nearest waypoint's floor point
  // (tip - clearance * up; up = +z_R on this bench), and its lateral distance.
  std::pair<double, double> floor_z_mm(const Eigen::Vector3d& tip_mm) const;
  // The UR5 simulator's JSON summary (stops it: SIGTERM).
  std::string stop_ur5_sim_and_summary();
  std::string logs_tail() const;
  // What the monitor's own latest SafetyStatus says (false before its first).
  bool monitor_armed(const std::string& name) const;

 private:
  std::vector<std::string> component_argv(const std::string& name) const;
  std::string name_;
  BenchConfig config_;
  std::string dir_;
  int domain_ = 0;
  std::uint16_t rt_port_ = 0, dashboard_port_ = 0;
  std::size_t sim_log_mark_ = 0;  // size of the simulator's log at the last EXECUTE
  std::string T_robot_tracker_;
  std::map<std::string, std::unique_ptr<core::ChildProcess>> processes_;
  std::unique_ptr<Harness> harness_;
  ArmWatcher arm_;
};

// One row of the suite's table; printed by the test and collected for the summary.
struct FaultRow {
  std::string fault;
  std::string rule;
  double standstill_ms = -1;  // < 0: never within the test's wait
  bool pass = false;
  std::string note;
};
void record_row(const FaultRow& row);
void print_table();

}  // namespace lamina::faults
