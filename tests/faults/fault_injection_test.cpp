// The fault-injection suite (issue 10): for each fault, during a simulated grinding run with
// every component in its own process (tests/support/bench: BenchRun), the arm must stop; the
// time from the fault (when this harness injects it) to the simulator's arm standing still is
// printed as a table row (and the whole table at the end when the executable runs all of them).
//
// Faults are injected with the real means: kill -9 of a process; SIGUSR1 to a simulator that
// was started with a fault to apply on it (stream stall, corrupt packets, a marker occluded or
// moved); a MotionProgram forged on the bus.
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "bench_run.hpp"
#include "lamina/core/clock.hpp"
#include "planningPubSubTypes.h"

using namespace std::chrono_literals;
using lamina::testing::ArmSample;
using lamina::testing::BenchDeployment;
using lamina::testing::BenchRun;
using lamina::testing::BenchSceneOptions;

namespace {

// The ur5_adapter's stop_deceleration_m_s2 (default, bench.yaml does not set it).
constexpr double kStopDecelerationM_s2 = 3.0;
// Faults strike once the simulator runs this waypoint (0 is the approach from the safe height).
constexpr int kFaultAtWaypoint = 4;

// ------------------------------------------------------------------------------------ table
// One row of the suite's table; printed by the test and collected for the summary.
struct FaultRow {
  std::string fault;
  std::string rule;
  double standstill_ms = -1;  // < 0: never within the test's wait
  double travel_mm = -1;      // the tip's path from the fault to standstill; < 0: not seen
  double past_floor_mm = -1;  // deepest point under the margin-lifted floor (0: never under)
  bool pass = false;
  std::string note;
  // Stops before the fault (the run is failed then, never re-run): 0, or the rule that fired.
  std::string false_stops = "0";
};

std::mutex table_m;
std::vector<FaultRow> table;

std::string table_line(const FaultRow& row) {
  char ms[32];
  if (row.standstill_ms >= 0) {
    std::snprintf(ms, sizeof ms, "%.1f", row.standstill_ms);
  } else {
    std::snprintf(ms, sizeof ms, "never");
  }
  char travel[32] = "n/a", depth[32] = "n/a";
  if (row.travel_mm >= 0) std::snprintf(travel, sizeof travel, "%.2f", row.travel_mm);
  if (row.past_floor_mm >= 0) std::snprintf(depth, sizeof depth, "%.3f", row.past_floor_mm);
  return "| " + row.fault + " | " + row.rule + " | " + ms + " | " + travel + " | " + depth + " | " +
         row.false_stops + " | " + (row.pass ? "pass" : "FAIL") + " | " + row.note + " |\n";
}

void record_row(FaultRow row) {
  // The suite runs over RTDE and, in CI, once more over 30003: the rows say which.
  if (BenchDeployment::default_ur_interface() == "realtime") row.fault += " [30003]";
  std::printf("%s", table_line(row).c_str());
  std::fflush(stdout);
  std::lock_guard<std::mutex> lock(table_m);
  table.push_back(row);
  if (const char* path = std::getenv("LAMINA_FAULTS_TABLE"))
    std::ofstream(path, std::ios::app) << table_line(row);
}

void print_table() {
  std::lock_guard<std::mutex> lock(table_m);
  if (table.empty()) return;
  std::printf(
      "\n| fault | detected by rule | fault -> arm standing still (ms) | travel after the fault "
      "(mm) | deepest under the floor (mm) | false stops before the fault | result | note "
      "|\n|---|---|---|---|---|---|---|---|\n");
  for (const auto& r : table) std::printf("%s", table_line(r).c_str());
}

// ------------------------------------------------------------------------------------ bench
// The simulators' fault knobs a test starts them with (applied on SIGUSR1).
struct SimKnobs {
  std::vector<std::string> ur5_sim_args;
  std::vector<std::string> ndi_sim_args;
};

// The suite's bench, on a domain and in a folder of the test's own: one process per component
// (the two safety monitors too), the monitors' limits tight enough that each fault stops the arm.
BenchRun fault_bench(const std::string& name, const SimKnobs& knobs = {}) {
  BenchSceneOptions scene;
  // A 6 x 6 mm box (x/y in the box frame) around the original's centre: a run of ~10-20 s.
  scene.box_half_x_mm = 3;
  scene.box_half_y_mm = 3;
  // The tracker's noise as the bench ships it: bench_scene.py's 0.25 mm (the Vicra's figure).
  scene.tracker_noise_mm.reset();
  BenchDeployment d;
  d.tag = name;
  d.split = true;
  // The monitor, not the controller's own force protection, must stop the arm here.
  d.ur5_sim_args = {"--pstop-force-n", "0"};
  d.ur5_sim_args.insert(d.ur5_sim_args.end(), knobs.ur5_sim_args.begin(), knobs.ur5_sim_args.end());
  d.ndi_sim_args = knobs.ndi_sim_args;
  // No monitor setting is changed for the suite: bench.yaml's thresholds, as shipped (force
  // 100 N, force rate 3000 N/s, state 100 ms, markers 400 ms, tool pose deadline 150 ms).
  return BenchRun(
      lamina::testing::make_bench_scene(lamina::testing::temp_dir("faults_" + name), scene), d);
}

// Simulators, the arm watched and jogged above the box, the harness on the bus, the components;
// the box from `lamina operator box`; then a verified plan and the planner's program.
void start(BenchRun& run) {
  ASSERT_TRUE(run.start_simulators());
  run.watch_arm();
  ASSERT_TRUE(run.jog_tool_above_box(40));
  run.join_bus();
  run.start_components();
  ASSERT_TRUE(run.wait_robot_registered(60s));
  // The box, once: `lamina operator box` returns when the sampler answered this edit.
  ASSERT_EQ(run.send_box(1, 60), 0)
      << lamina::testing::read_file(run.dir() + "/operator_box.log") << run.logs_tail();
  ASSERT_TRUE(run.bus().wait_verified_plan(20s)) << "no verified plan" << run.logs_tail();
  ASSERT_TRUE(run.bus().wait_program(10s))
      << "the planner's MotionProgram never arrived" << run.logs_tail();
}

// Re-arms both monitors, sends EXECUTE for the verified plan and waits until the arm moves.
void arm_and_execute(BenchRun& run) {
  auto& bus = run.bus();
  const auto plan_hash = bus.plan()->plan_hash().to_string();
  ASSERT_TRUE(bus.rearm_until_primary_armed(30s)) << "the monitor never armed:\n"
                                                  << bus.events_text() << run.logs_tail();
  // Discovery can be one-sided for a second on this VM, so the backup may not have heard the
  // first re-arms.
  ASSERT_TRUE(bus.rearm_until_status_armed("monitor_backup", 30s))
      << "the backup monitor never armed" << run.logs_tail();
  std::this_thread::sleep_for(600ms);  // past the startup stops' repeats (5 x 100 ms)
  bus.stamp_events();                  // the start-up stops are not the faults' stops
  run.mark_sim_log();
  bus.send_execute(plan_hash);
  ASSERT_TRUE(run.arm().wait_moving(0.002, 10s)) << "the arm never moved" << run.logs_tail();
}

// The UR5 simulator's JSON summary (stops it: SIGTERM).
std::string stop_ur5_sim_and_summary(BenchRun& run) {
  run.stop_ur5_sim(5s);
  return run.ur5_sim_summary();
}

// The floor height under a tip position (mm, R): the nearest waypoint's floor point
// (tip - clearance * up; up = +z_R on this bench), and its lateral distance.
std::pair<double, double> floor_z_mm(const lamina::GrindingPath& plan,
                                     const Eigen::Vector3d& tip_mm) {
  double best_d = 1e18, z = 0;
  for (const auto& w : plan.waypoints()) {
    const double dx = w.tip_robot_mm().x() - tip_mm.x(), dy = w.tip_robot_mm().y() - tip_mm.y();
    const double d = std::hypot(dx, dy);
    if (d < best_d) {
      best_d = d;
      z = w.tip_robot_mm().z() - w.floor_clearance_mm();
    }
  }
  return {z, best_d};
}

// ------------------------------------------------------------------------------------ faults
double ms_since(std::int64_t t_ns, std::int64_t since_ns) {
  return static_cast<double>(t_ns - since_ns) * 1e-6;
}

std::string join(const std::set<std::string>& s) {
  std::string out;
  for (const auto& x : s) out += (out.empty() ? "" : " | ") + x;
  return out;
}

// Every movel of a program moved by shift_mm (frame R) and run speed_factor times faster.
std::string edit_moves(const std::string& script, const Eigen::Vector3d& shift_mm,
                       double speed_factor) {
  std::istringstream in(script);
  std::string line, out;
  const std::regex movel(
      R"(^(\s*movel\(p\[)([^,]+),\s*([^,]+),\s*([^,]+)(,[^\]]*\], a=[^,]+, v=)([^,]+)(,.*)$)");
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_match(line, m, movel)) {
      char xyz[128], v[32];
      std::snprintf(xyz, sizeof xyz, "%.6f, %.6f, %.6f",
                    std::stod(m[2].str()) + shift_mm.x() / 1000.0,
                    std::stod(m[3].str()) + shift_mm.y() / 1000.0,
                    std::stod(m[4].str()) + shift_mm.z() / 1000.0);
      std::snprintf(v, sizeof v, "%.6f", std::stod(m[6].str()) * speed_factor);
      line = m[1].str() + xyz + m[5].str() + v + m[7].str();
    }
    out += line + "\n";
  }
  return out;
}

// Every movel target of a program `dz_mm` lower (the tool axis is -z_R on this bench).
std::string lower_targets(const std::string& script, double dz_mm) {
  return edit_moves(script, Eigen::Vector3d(0, 0, -dz_mm), 1.0);
}

// A program sent straight to the controller (no bus reader sees it) in place of the running one.
std::function<void(BenchRun&)> stray_program(const Eigen::Vector3d& shift_mm, double speed_factor) {
  return [shift_mm, speed_factor](BenchRun& r) {
    ASSERT_TRUE(r.send_script_to_controller(
        edit_moves(r.bus().program()->script(), shift_mm, speed_factor)));
  };
}

// What the tip did between the fault and standstill, from the controller's stream: the length
// of its path, and how far it went under the plan's margin-lifted floor (within 2 mm of the
// path laterally). Not known when the stream was blind over that time (no samples).
void measure_after_fault(BenchRun& run, std::int64_t fault_ns, std::int64_t still_ns,
                         FaultRow& row) {
  const auto plan = run.bus().plan();
  std::optional<Eigen::Vector3d> last;
  double travel = 0, past = 0;
  std::size_t n = 0;
  for (const auto& s : run.arm().samples_since(fault_ns)) {
    if (s.received_ns > still_ns) break;
    const Eigen::Vector3d p_mm = s.tcp_m * 1000.0;
    if (last) travel += (p_mm - *last).norm();
    last = p_mm;
    ++n;
    if (plan) {
      const auto [floor_mm, lateral_mm] = floor_z_mm(*plan, p_mm);
      if (lateral_mm < 2.0) past = std::max(past, floor_mm - p_mm.z());
    }
  }
  if (n < 2) return;
  row.travel_mm = travel;
  row.past_floor_mm = past;
}

std::uint64_t stopl_count(const std::string& summary_json) {
  const auto j = nlohmann::json::parse(summary_json, nullptr, false);
  return j.is_object() && j.contains("stopl_received") ? j["stopl_received"].get<std::uint64_t>()
                                                       : 0;
}

struct Fault {
  Fault(std::string l, SimKnobs k, std::function<void(BenchRun&)> i, std::set<std::string> r,
        std::string s = "monitor")
      : label(std::move(l)),
        knobs(std::move(k)),
        inject(std::move(i)),
        rules(std::move(r)),
        source(std::move(s)) {}
  std::string label;
  SimKnobs knobs;
  std::function<void(BenchRun&)> inject;
  std::set<std::string> rules;                  // the stop must name one of these
  std::string source = "monitor";               // the monitor expected to speak
  std::chrono::milliseconds budget = 3s;        // fault -> standstill
  std::function<void(BenchRun&)> before_fault;  // after the arm moves, before the fault
  bool power_off = false;  // a power-off rule: the controller must report POWER_OFF after it
};

constexpr int kRobotModePowerOff = 3;  // UR robot mode POWER_OFF in the real-time stream

// Whether the controller's own stream reports POWER_OFF after since_ns (waits up to 3 s).
bool controller_powered_off(BenchRun& run, std::int64_t since_ns) {
  const auto until = std::chrono::steady_clock::now() + 3s;
  while (std::chrono::steady_clock::now() < until) {
    for (const auto& s : run.arm().samples_since(since_ns))
      if (s.robot_mode == kRobotModePowerOff) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

// Start, arm, execute, let it grind a little, inject, wait for standstill, check the rule and
// that the controller was stopped (stopl), not that the program ran out.
void run_fault(const std::string& name, const Fault& f) {
  BenchRun run = fault_bench(name, f.knobs);
  start(run);
  if (::testing::Test::HasFatalFailure()) return;
  // No second try: a stop before the fault is a false stop, and a failed run (its row says so).
  run.bus().stamp_events();
  const auto t_exec = lamina::core::monotonic_ns();
  arm_and_execute(run);
  if (::testing::Test::HasFatalFailure()) return;
  const bool reached = run.wait_waypoint(kFaultAtWaypoint, 20s);
  if (const auto s = run.arm().latest(); !reached || !s || !s->playing) {
    const auto spurious = run.bus().first_stop_event_after(t_exec, 100ms);
    FaultRow row;
    row.fault = f.label;
    row.rule = "false stop before the fault: " +
               (spurious ? spurious->first + " (" + spurious->second + ")" : std::string("none"));
    row.false_stops = spurious ? "1: " + spurious->first : "1: program ended early";
    row.standstill_ms = -1;
    row.pass = false;
    record_row(row);
    FAIL() << "the run never reached waypoint " << kFaultAtWaypoint << " (" << row.rule << ")\n"
           << run.bus().events_text() << run.logs_tail();
  }
  if (f.before_fault) f.before_fault(run);
  if (::testing::Test::HasFatalFailure()) return;
  const auto pre = run.arm().latest();
  ASSERT_TRUE(pre && pre->playing) << "the program was no longer running before the fault:\n"
                                   << run.bus().events_text() << run.logs_tail();

  run.bus().stamp_events();
  const std::int64_t fault_ns = lamina::core::monotonic_ns();
  f.inject(run);
  const auto still = run.arm().wait_standstill(fault_ns, f.budget);
  const auto event = run.bus().first_stop_event_after(fault_ns, 2s);
  const bool powered_off = f.power_off && controller_powered_off(run, fault_ns);
  const auto summary = stop_ur5_sim_and_summary(run);
  FaultRow row;
  row.fault = f.label;
  if (f.power_off)
    row.note = powered_off ? "controller reported POWER_OFF" : "no POWER_OFF in the stream";
  row.rule = event ? event->first + " (" + event->second + ")" : "none";
  row.standstill_ms = still ? ms_since(still->received_ns, fault_ns) : -1;
  if (still) measure_after_fault(run, fault_ns, still->received_ns, row);
  // A stalled or corrupted stream blinds this watcher as much as the adapter: the first good
  // packet after the fault already shows the arm still. Then the standstill is the first stopl
  // or dashboard stop the simulator logged (its clock mapped onto ours through the least
  // delayed packet of the 200 ms before the fault) plus the deceleration v / a (a >= 3 m/s^2).
  // Blind: a gap of more than 0.1 s of controller time between the fault and standstill (the
  // last packets sent before the stall may still arrive after the fault's time).
  const auto after = run.arm().samples_since(fault_ns);
  bool blind = false;
  double previous_s = pre->controller_time_s;
  for (const auto& s : after) {
    if (still && s.received_ns > still->received_ns) break;
    if (s.controller_time_s - previous_s > 0.1) blind = true;
    previous_s = s.controller_time_s;
  }
  if (still && blind) {
    const auto offset = run.arm().clock_offset_ns(fault_ns - 200'000'000, fault_ns);
    const double fault_ctrl_s = offset ? static_cast<double>(fault_ns - *offset) * 1e-9 : 0;
    for (const double t : run.sim_stop_times_s()) {
      if (!offset || t < fault_ctrl_s) continue;
      const double decel_s = pre->speed_m_s / kStopDecelerationM_s2;
      row.standstill_ms = (t + decel_s - fault_ctrl_s) * 1e3;
      row.note += (row.note.empty() ? "" : "; ") +
                  std::string("stream blind: sim's log (first stopl / dashboard stop) + v/a");
      row.travel_mm = row.past_floor_mm = -1;  // the blind stretch is not in the samples
      break;
    }
  }
  row.pass = still && event && f.rules.count(event->first) && event->second == f.source &&
             stopl_count(summary) > 0 && (!f.power_off || powered_off);
  record_row(row);
  ASSERT_TRUE(still) << "the arm did not stand still within " << f.budget.count() << " ms"
                     << run.logs_tail();
  ASSERT_TRUE(event) << "no stop event after the fault";
  EXPECT_TRUE(f.rules.count(event->first))
      << "stopped by " << event->first << ", expected " << join(f.rules);
  EXPECT_EQ(event->second, f.source);
  EXPECT_GT(stopl_count(summary), 0u) << "the controller got no stopl: " << summary;
  if (f.power_off) EXPECT_TRUE(powered_off) << "a power-off rule, and no POWER_OFF reported";
}

// A simulator fault applied on SIGUSR1.
std::function<void(BenchRun&)> usr1(const std::string& process) {
  return [process](BenchRun& r) { r.signal(process, SIGUSR1); };
}

std::function<void(BenchRun&)> kill9(const std::string& process) {
  return [process](BenchRun& r) { r.kill_hard(process); };
}

}  // namespace

TEST(FaultInjection, KillPlanner) {
  run_fault("kill_planner", {"kill -9 planner", {}, kill9("planner"), {"R1_component_lost"}});
}

TEST(FaultInjection, KillRegistration) {
  run_fault("kill_registration",
            {"kill -9 registration", {}, kill9("registration"), {"R1_component_lost"}});
}

TEST(FaultInjection, KillTrackerAdapter) {
  run_fault("kill_tracker", {"kill -9 tracker (ndi_adapter)",
                             {},
                             kill9("tracker"),
                             {"R4_marker_missing", "R1_component_lost"}});
}

TEST(FaultInjection, StateStreamStalled) {
  SimKnobs c;
  c.ur5_sim_args = {"--usr1-stall-ms", "1500"};
  run_fault(
      "stall",
      {"robot state stream stalled 1.5 s (sim)", c, usr1("sim_ur5"), {"R1_robot_state_missing"}});
}

TEST(FaultInjection, NaNInRobotState) {
  // The simulator's corrupt knob puts NaN in every double of 500 packets (1 s); the adapter's
  // decoder rejects them, so the monitor sees the state go missing (R5 would catch a NaN that
  // got through; tests/safety/monitor_dds_test.cpp covers that on the bus).
  SimKnobs c;
  c.ur5_sim_args = {"--usr1-corrupt", "500"};
  run_fault("nan", {"NaN in RobotState (sim corrupt, 1 s)",
                    c,
                    usr1("sim_ur5"),
                    {"R1_robot_state_missing", "R5_bad_input"}});
}

TEST(FaultInjection, TrackerLinkCut) {
  run_fault("link_cut",
            {"tracker link cut (kill -9 NDI sim)", {}, kill9("sim_ndi"), {"R4_marker_missing"}});
}

TEST(FaultInjection, RegistrationMarkerOccluded) {
  SimKnobs c;
  c.ndi_sim_args = {"--usr1-hide", "M_R"};
  run_fault("occluded", {"marker M_R occluded", c, usr1("sim_ndi"), {"R4_marker_missing"}});
}

TEST(FaultInjection, BaseMarkerMoved2mm) {
  SimKnobs c;
  c.ndi_sim_args = {"--usr1-shift-mm", "M_B", "2", "0", "0"};
  run_fault("base_moved", {"base marker M_B moved 2 mm", c, usr1("sim_ndi"), {"R4_marker_shift"}});
}

TEST(FaultInjection, ForgedProgramWithWrongHash) {
  // A program whose targets go 3 mm below the verified ones, labelled with another hash.
  run_fault("forged_hash", {"forged MotionProgram, wrong hash (targets 3 mm below)",
                            {},
                            [](BenchRun& r) {
                              lamina::MotionProgram p = *r.bus().program();
                              p.program_id("forged-1");
                              p.plan_hash("xxh3_128:00000000000000000000000000000000");
                              p.script(lower_targets(p.script(), 3.0));
                              r.bus().publish_program(p);
                            },
                            {"R6_program_not_verified_plan"}});
}

TEST(FaultInjection, KillPrimaryMonitorThenStall) {
  // The primary dies (nothing stops: the backup watches the same things and all is well),
  // then the stream stalls: the backup must stop the arm.
  SimKnobs c;
  c.ur5_sim_args = {"--usr1-stall-ms", "1500"};
  Fault f{"kill -9 monitor, then stream stalled",
          c,
          usr1("sim_ur5"),
          {"R1_robot_state_missing"},
          "monitor_backup"};
  f.before_fault = [](BenchRun& r) {
    const auto killed_ns = lamina::core::monotonic_ns();
    r.kill_hard("monitor");
    std::this_thread::sleep_for(1500ms);
    ASSERT_FALSE(r.arm().standstill_after(killed_ns))
        << "the arm stopped on the primary's death alone";
  };
  run_fault("kill_monitor", f);
}

// kill -9 of the UR5 adapter: the simulator, like a real UR running a program sent over
// 30002/30003, keeps running the program when its client disappears, and the adapter's stopl
// path is gone with it. The monitors notice the adapter's death (heartbeat, R1_component_lost)
// and stop the arm over their own dashboard connection (`stop` on 29999, which accepts several
// clients).
TEST(FaultInjection, KillUr5AdapterTheMonitorsStopTheArmOverTheDashboard) {
  BenchRun run = fault_bench("kill_ur5");
  start(run);
  if (HasFatalFailure()) return;
  arm_and_execute(run);
  if (HasFatalFailure()) return;
  ASSERT_TRUE(run.wait_waypoint(kFaultAtWaypoint, 20s))
      << "the run never reached the grinding" << run.logs_tail();
  run.bus().stamp_events();
  const std::int64_t fault_ns = lamina::core::monotonic_ns();
  run.kill_hard("ur5");
  const auto event = run.bus().first_stop_event_after(fault_ns, 3s);
  const auto still = run.arm().wait_standstill(fault_ns, 5s);
  const auto summary = stop_ur5_sim_and_summary(run);
  FaultRow row;
  row.fault = "kill -9 ur5 (adapter)";
  row.rule = event ? event->first + " (" + event->second + ")" : "none";
  row.standstill_ms = still ? ms_since(still->received_ns, fault_ns) : -1;
  if (still) measure_after_fault(run, fault_ns, still->received_ns, row);
  // What stopped it, as the controller saw it: a dashboard `stop` that aborted the running
  // program (the adapter, the only other client, is dead; nothing else here speaks dashboard),
  // and no stopl after the fault (no adapter left to send one).
  const auto summary_json = nlohmann::json::parse(summary, nullptr, false);
  const bool dashboard_stop = [&] {
    std::ifstream log(run.dir() + "/sim_ur5.log");
    for (std::string line; std::getline(log, line);)
      if (line.find("aborted: dashboard stop") != std::string::npos) return true;
    return false;
  }();
  const auto dashboard_stops = summary_json.is_object() && summary_json.contains("dashboard_stops")
                                   ? summary_json["dashboard_stops"].get<std::uint64_t>()
                                   : 0u;
  row.pass = event.has_value() && still.has_value() && dashboard_stop;
  row.note = dashboard_stop ? "the controller logged the program aborted by a dashboard stop (" +
                                  std::to_string(dashboard_stops) + " dashboard stops counted)"
                            : "no dashboard stop reached the controller";
  record_row(row);
  EXPECT_TRUE(dashboard_stop) << "the arm stopped, but not by the monitors' dashboard stop: "
                              << summary;
  ASSERT_TRUE(event) << "the monitor did not notice the adapter's death" << run.logs_tail();
  ASSERT_TRUE(still) << "the arm was not stopped without its adapter" << run.logs_tail();
  (void)summary;  // its stopl count includes the adapter's stopls for the monitors' startup stops
}

// The rules on the arm's own motion, end to end: another client of the controller replaces
// the verified program with one that runs three times as fast (R3: over the plan's v_max), or
// one 5 mm to the side of the plan (R2: out of the 2 mm corridor). The monitors see only what
// the controller reports.
// One cycle of the controller's state with a TCP speed of 50 m/s (no UR5 moves so; the
// monitor's plausibility limit is 3 m/s): bad input, the arm stopped (R5), not read as a fast
// arm (R3) or dropped as a broken packet (R1).
TEST(FaultInjection, AnImplausibleRobotStateIsBadInput) {
  SimKnobs c;
  c.ur5_sim_args = {"--usr1-implausible-speed"};
  run_fault(
      "implausible",
      {"RobotState with a TCP speed of 50 m/s (one cycle)", c, usr1("sim_ur5"), {"R5_bad_input"}});
}

TEST(FaultInjection, AStrayProgramThreeTimesFasterThanThePlan) {
  run_fault("overspeed", {"stray program on the controller, 3x the plan's speeds",
                          {},
                          stray_program(Eigen::Vector3d::Zero(), 3.0),
                          {"R3_tcp_speed"}});
}

TEST(FaultInjection, AStrayProgramBesideThePlansCorridor) {
  run_fault("corridor", {"stray program on the controller, 5 mm beside the plan",
                         {},
                         stray_program(Eigen::Vector3d(0, 5, 0), 1.0),
                         {"R2_outside_corridor"}});
}

// A hard inclusion: the bone pushes back up the bit, rising to 150 N over 300 ms (500 N/s, under
// the 3000 N/s force-rate limit) and held for half a second. R3_force (bench.yaml: 100 N)
// stops the arm and powers it off.
TEST(FaultInjection, AHardInclusionPushesTheToolPastTheForceLimit) {
  SimKnobs c;
  c.ur5_sim_args = {"--usr1-push-n", "150", "--usr1-push-ms", "800", "--usr1-push-ramp-ms", "300"};
  Fault f("hard inclusion: the tool pushed to 150 N over 0.3 s (limit 100 N)", c, usr1("sim_ur5"),
          {"R3_force"});
  f.power_off = true;
  run_fault("force", f);
}

// The force jumps by 45 N within a cycle (a burr catching an edge): with the grinding force
// under the 100 N limit, but 4500 N/s over the 10 ms window, 1.5 times the 3000 N/s force-rate
// limit. R3_force_rate stops the arm and powers it off.
TEST(FaultInjection, AForceRisingTooFastTripsTheForceRateRule) {
  SimKnobs c;
  c.ur5_sim_args = {"--usr1-push-n", "45", "--usr1-push-ms", "500"};
  Fault f("force step of 45 N (4500 N/s against 3000 N/s)", c, usr1("sim_ur5"), {"R3_force_rate"});
  f.power_off = true;
  run_fault("force_rate", f);
}

TEST(FaultInjection, ScriptAlteredUnderTheVerifiedHash) {
  // The verified plan's own hash on a script whose targets go 3 mm below: the monitor decodes
  // the script on arrival, finds it is not the plan and stops the running arm.
  run_fault("altered_script", {"MotionProgram altered under the verified hash (targets 3 mm below)",
                               {},
                               [](BenchRun& r) {
                                 lamina::MotionProgram p = *r.bus().program();
                                 p.program_id("altered-1");
                                 p.script(lower_targets(p.script(), 3.0));
                                 r.bus().publish_program(p);
                               },
                               {"R6_program_differs_from_plan"}});
}

// A program below the floor that no reader of the bus sees: another client of the controller
// sends the plan's script 3 mm lower straight to its secondary port while the verified program
// runs, and the controller runs that one instead. The arm really goes below the floor; R2 must
// stop it with a power-off, which the controller's own stream then reports. Fault time: the
// first state in which the simulator's tip is below the floor.
TEST(FaultInjection, AStrayProgramOnTheControllerGoesBelowTheFloor) {
  BenchRun run = fault_bench("below_floor");
  start(run);
  if (HasFatalFailure()) return;
  // At half the plan's speeds: at full speed the deeper cut pushes the force past bench.yaml's
  // 100 N first and R3_force stops the arm before the tip reaches the floor (seen at 101.5 N);
  // slower, the removal rate and so the force stay lower, and only the floor rule can stop it.
  const std::string lowered =
      edit_moves(run.bus().program()->script(), Eigen::Vector3d(0, 0, -3.0), 0.5);
  const std::int64_t start_ns = lamina::core::monotonic_ns();
  arm_and_execute(run);
  if (HasFatalFailure()) return;
  ASSERT_TRUE(run.send_script_to_controller(lowered));
  const lamina::GrindingPath plan = *run.bus().plan();
  // The first state below the floor (within the corridor laterally).
  std::optional<ArmSample> below;
  const auto until = std::chrono::steady_clock::now() + 45s;
  while (!below && std::chrono::steady_clock::now() < until) {
    for (const auto& s : run.arm().samples_since(start_ns)) {
      const auto [floor_mm, lateral_mm] = floor_z_mm(plan, s.tcp_m * 1000);
      if (lateral_mm < 2.0 && s.tcp_m.z() * 1000 < floor_mm) {
        below = s;
        break;
      }
    }
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(below) << "the tip never went below the floor; events:\n"
                     <<
      [&] {
        std::string e;
        double best = 1e9, best_lat = 0, z0 = 0, z1 = 0;
        for (const auto& s : run.arm().samples_since(start_ns)) {
          const auto [floor_mm, lateral_mm] = floor_z_mm(plan, s.tcp_m * 1000);
          if (s.tcp_m.z() * 1000 - floor_mm < best) {
            best = s.tcp_m.z() * 1000 - floor_mm;
            best_lat = lateral_mm;
            z0 = s.tcp_m.z() * 1000;
            z1 = floor_mm;
          }
        }
        e += "closest to the floor: " + std::to_string(best) + " mm above, lateral " +
             std::to_string(best_lat) + " z " + std::to_string(z0) + " floor " +
             std::to_string(z1) + "\n";
        return e + run.bus().events_text();
      }() << run.logs_tail();
  const auto still = run.arm().wait_standstill(below->received_ns, 3s);
  const auto event = run.bus().first_stop_event_after(below->received_ns - 50'000'000, 2s);
  // The power-off the rule asks for, as the controller itself reports it (robot mode POWER_OFF
  // in its real-time stream), not only a stop.
  bool powered_off = false;
  const auto off_until = std::chrono::steady_clock::now() + 3s;
  while (!powered_off && std::chrono::steady_clock::now() < off_until) {
    for (const auto& s : run.arm().samples_since(below->received_ns))
      powered_off = powered_off || s.robot_mode == kRobotModePowerOff;
    std::this_thread::sleep_for(20ms);
  }
  const auto summary = stop_ur5_sim_and_summary(run);
  FaultRow row;
  row.fault = "stray program on the controller, 3 mm below the floor, half speed";
  row.rule = event ? event->first + " (" + event->second + ")" : "none";
  row.standstill_ms = still ? ms_since(still->received_ns, below->received_ns) : -1;
  if (still) measure_after_fault(run, below->received_ns, still->received_ns, row);
  const bool r2 = event && event->first == "R2_below_floor";
  row.pass = still && r2 && powered_off;
  row.note = std::string("fault time: first state below the floor; ") +
             (powered_off ? "controller reported POWER_OFF" : "no POWER_OFF in the stream");
  record_row(row);
  ASSERT_TRUE(still) << run.logs_tail();
  EXPECT_TRUE(r2) << (event ? event->first : "no event") << "\n" << run.bus().events_text();
  EXPECT_TRUE(powered_off) << "R2_below_floor asks for a power-off; the controller never reported "
                              "POWER_OFF";
  (void)summary;
}

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  const int rc = RUN_ALL_TESTS();
  print_table();
  return rc;
}
