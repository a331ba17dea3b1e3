// The fault-injection suite (issue 10): for each fault, during a simulated grinding run with
// every component in its own process (bench_run.hpp), the arm must stop; the time from the
// fault (when this harness injects it) to the simulator's arm standing still is printed as a
// table row (and the whole table at the end when the executable runs all of them).
//
// Faults are injected with the real means: kill -9 of a process; SIGUSR1 to a simulator that
// was started with a fault to apply on it (stream stall, corrupt packets, a marker occluded or
// moved); a MotionProgram forged on the bus.
#include <gtest/gtest.h>
#include <signal.h>

#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "bench_run.hpp"
#include "lamina/core/clock.hpp"
#include "planningPubSubTypes.h"

using namespace std::chrono_literals;
using lamina::faults::BenchConfig;
using lamina::faults::BenchRun;
using lamina::faults::FaultRow;

namespace {

// The ur5_adapter's stop_deceleration_m_s2 (default, bench.yaml does not set it).
constexpr double kStopDecelerationM_s2 = 3.0;
// Faults strike once the simulator runs this waypoint (0 is the approach from the safe height).
constexpr int kFaultAtWaypoint = 4;

double ms_since(std::int64_t t_ns, std::int64_t since_ns) {
  return static_cast<double>(t_ns - since_ns) * 1e-6;
}

std::string join(const std::set<std::string>& s) {
  std::string out;
  for (const auto& x : s) out += (out.empty() ? "" : " | ") + x;
  return out;
}

// Every movel target of a program `dz_mm` lower (the tool axis is -z_R on this bench).
std::string lower_targets(const std::string& script, double dz_mm) {
  std::istringstream in(script);
  std::string line, out;
  const std::regex movel(R"(^(\s*movel\(p\[)([^,]+),\s*([^,]+),\s*([^,]+)(,.*)$)");
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_match(line, m, movel)) {
      char z[64];
      std::snprintf(z, sizeof z, "%.6f", std::stod(m[4].str()) - dz_mm / 1000.0);
      line = m[1].str() + m[2].str() + ", " + m[3].str() + ", " + z + m[5].str();
    }
    out += line + "\n";
  }
  return out;
}

std::uint64_t stopl_count(const std::string& summary_json) {
  const auto j = nlohmann::json::parse(summary_json, nullptr, false);
  return j.is_object() && j.contains("stopl_received") ? j["stopl_received"].get<std::uint64_t>()
                                                       : 0;
}

struct Fault {
  Fault(std::string l, BenchConfig c, std::function<void(BenchRun&)> i, std::set<std::string> r,
        std::string s = "monitor")
      : label(std::move(l)),
        config(std::move(c)),
        inject(std::move(i)),
        rules(std::move(r)),
        source(std::move(s)) {}
  std::string label;
  BenchConfig config;
  std::function<void(BenchRun&)> inject;
  std::set<std::string> rules;                  // the stop must name one of these
  std::string source = "monitor";               // the monitor expected to speak
  std::chrono::milliseconds budget = 3s;        // fault -> standstill
  std::function<void(BenchRun&)> before_fault;  // after the arm moves, before the fault
};

// Start, arm, execute, let it grind a little, inject, wait for standstill, check the rule and
// that the controller was stopped (stopl), not that the program ran out.
void run_fault(const std::string& name, const Fault& f) {
  BenchRun run(name, f.config);
  run.start();
  if (::testing::Test::HasFatalFailure()) return;
  // Under load (ctest -j2 runs two benches: ~25 processes on 2 cores) the monitors sometimes
  // stop the arm before the fault: a heartbeat or the state stream starved past its limit
  // (the safe side). Then re-arm and execute again, and say so in the row.
  std::string retries;
  for (int attempt = 0;; ++attempt) {
    run.stamp_events();
    const auto t_exec = lamina::core::monotonic_ns();
    run.arm_and_execute();
    if (::testing::Test::HasFatalFailure()) return;
    if (run.wait_waypoint(kFaultAtWaypoint, 20s)) {
      if (const auto s = run.arm().latest(); s && s->playing) break;
    }
    const auto spurious = run.first_stop_event_after(t_exec, 100ms);
    retries += (retries.empty() ? "" : ", ") + (spurious ? spurious->first : std::string("?"));
    ASSERT_LT(attempt, 2) << "the run never reached waypoint " << kFaultAtWaypoint
                          << " (stops: " << retries << ")" << run.logs_tail();
  }
  if (f.before_fault) f.before_fault(run);
  if (::testing::Test::HasFatalFailure()) return;
  const auto pre = run.arm().latest();
  ASSERT_TRUE(pre && pre->playing) << "the program was no longer running before the fault:\n"
                                   <<
      [&] {
        std::string s;
        for (const auto& l : run.event_lines()) s += l + "\n";
        return s;
      }() << run.logs_tail();

  run.stamp_events();
  const std::int64_t fault_ns = lamina::core::monotonic_ns();
  f.inject(run);
  const auto still = run.arm().wait_standstill(fault_ns, f.budget);
  const auto event = run.first_stop_event_after(fault_ns, 2s);
  const auto summary = run.stop_ur5_sim_and_summary();
  FaultRow row;
  row.fault = f.label;
  row.rule = event ? event->first + " (" + event->second + ")" : "none";
  row.standstill_ms = still ? ms_since(still->received_ns, fault_ns) : -1;
  // A stalled or corrupted stream blinds this watcher as much as the adapter: the first good
  // packet after the fault already shows the arm still. Then the standstill is the first stopl
  // or dashboard stop the simulator logged (its clock mapped onto ours through the least
  // delayed packet of the 200 ms before the fault) plus the deceleration v / a (a >= 3 m/s^2).
  const auto after = run.arm().samples_since(fault_ns);
  if (still && !after.empty() && after.front().controller_time_s - pre->controller_time_s > 0.1) {
    const auto offset = run.arm().clock_offset_ns(fault_ns - 200'000'000, fault_ns);
    const double fault_ctrl_s = offset ? static_cast<double>(fault_ns - *offset) * 1e-9 : 0;
    for (const double t : run.sim_stop_times_s()) {
      if (!offset || t < fault_ctrl_s) continue;
      const double decel_s = pre->speed_m_s / kStopDecelerationM_s2;
      row.standstill_ms = (t + decel_s - fault_ctrl_s) * 1e3;
      row.note = "stream blind: sim's log (first stopl / dashboard stop) + v/a";
      break;
    }
  }
  if (!retries.empty())
    row.note += (row.note.empty() ? "" : "; ") +
                std::string("re-run after a stop before the fault: ") + retries;
  row.pass = still && event && f.rules.count(event->first) && event->second == f.source &&
             stopl_count(summary) > 0;
  lamina::faults::record_row(row);
  ASSERT_TRUE(still) << "the arm did not stand still within " << f.budget.count() << " ms"
                     << run.logs_tail();
  ASSERT_TRUE(event) << "no stop event after the fault";
  EXPECT_TRUE(f.rules.count(event->first))
      << "stopped by " << event->first << ", expected " << join(f.rules);
  EXPECT_EQ(event->second, f.source);
  EXPECT_GT(stopl_count(summary), 0u) << "the controller got no stopl: " << summary;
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
  BenchConfig c;
  c.ur5_sim_args = {"--usr1-stall-ms", "1500"};
  run_fault(
      "stall",
      {"robot state stream stalled 1.5 s (sim)", c, usr1("sim_ur5"), {"R1_robot_state_missing"}});
}

TEST(FaultInjection, NaNInRobotState) {
  // The simulator's corrupt knob puts NaN in every double of 500 packets (1 s); the adapter's
  // decoder rejects them, so the monitor sees the state go missing (R5 would catch a NaN that
  // got through; tests/safety/monitor_dds_test.cpp covers that on the bus).
  BenchConfig c;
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
  BenchConfig c;
  c.ndi_sim_args = {"--usr1-hide", "M_R"};
  run_fault("occluded", {"marker M_R occluded", c, usr1("sim_ndi"), {"R4_marker_missing"}});
}

TEST(FaultInjection, BaseMarkerMoved2mm) {
  BenchConfig c;
  c.ndi_sim_args = {"--usr1-shift-mm", "M_B", "2", "0", "0"};
  run_fault("base_moved", {"base marker M_B moved 2 mm", c, usr1("sim_ndi"), {"R4_marker_shift"}});
}

TEST(FaultInjection, ForgedProgramWithWrongHash) {
  // A program whose targets go 3 mm below the verified ones, labelled with another hash.
  run_fault("forged_hash", {"forged MotionProgram, wrong hash (targets 3 mm below)",
                            {},
                            [](BenchRun& r) {
                              lamina::MotionProgram p = *r.program();
                              p.program_id("forged-1");
                              p.plan_hash("xxh3_128:00000000000000000000000000000000");
                              p.script(lower_targets(p.script(), 3.0));
                              r.publish_program(p);
                            },
                            {"R6_program_not_verified_plan"}});
}

TEST(FaultInjection, KillPrimaryMonitorThenStall) {
  // The primary dies (nothing stops: the backup watches the same things and all is well),
  // then the stream stalls: the backup must stop the arm.
  BenchConfig c;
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
  BenchRun run("kill_ur5", {});
  run.start();
  if (HasFatalFailure()) return;
  run.arm_and_execute();
  if (HasFatalFailure()) return;
  ASSERT_TRUE(run.wait_waypoint(kFaultAtWaypoint, 20s))
      << "the run never reached the grinding" << run.logs_tail();
  run.stamp_events();
  const std::int64_t fault_ns = lamina::core::monotonic_ns();
  run.kill_hard("ur5");
  const auto event = run.first_stop_event_after(fault_ns, 3s);
  const auto still = run.arm().wait_standstill(fault_ns, 5s);
  const auto summary = run.stop_ur5_sim_and_summary();
  FaultRow row;
  row.fault = "kill -9 ur5 (adapter)";
  row.rule = event ? event->first + " (" + event->second + ")" : "none";
  row.standstill_ms = still ? ms_since(still->received_ns, fault_ns) : -1;
  row.pass = event.has_value() && still.has_value();
  row.note = "stopped by the monitors' dashboard stop (no adapter left to send stopl)";
  lamina::faults::record_row(row);
  ASSERT_TRUE(event) << "the monitor did not notice the adapter's death" << run.logs_tail();
  ASSERT_TRUE(still) << "the arm was not stopped without its adapter" << run.logs_tail();
  (void)summary;  // its stopl count includes the adapter's stopls for the monitors' startup stops
}

// A waypoint below the floor that R6 cannot see: the program carries the verified plan's hash
// (a tampered script under the right label replaces the planner's in the adapter). The arm
// really goes below the floor; R2 must stop it (power off). Fault time: the first state in
// which the simulator's tip is below the floor.
TEST(FaultInjection, WaypointBelowFloorUnderTheVerifiedHash) {
  BenchRun run("below_floor", {});
  run.start();
  if (HasFatalFailure()) return;
  lamina::MotionProgram p = *run.program();
  p.program_id("forged-floor");
  p.script(lower_targets(p.script(), 3.0));
  run.publish_program(p);
  std::this_thread::sleep_for(300ms);
  const std::int64_t start_ns = lamina::core::monotonic_ns();
  run.arm_and_execute();
  if (HasFatalFailure()) return;
  // The first state below the floor (within the corridor laterally).
  std::optional<lamina::faults::ArmSample> below;
  const auto until = std::chrono::steady_clock::now() + 15s;
  while (!below && std::chrono::steady_clock::now() < until) {
    for (const auto& s : run.arm().samples_since(start_ns)) {
      const auto [floor_mm, lateral_mm] = run.floor_z_mm(s.tcp_m * 1000);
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
          const auto [floor_mm, lateral_mm] = run.floor_z_mm(s.tcp_m * 1000);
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
        for (const auto& l : run.event_lines()) e += l + "\n";
        return e;
      }() << run.logs_tail();
  const auto still = run.arm().wait_standstill(below->received_ns, 3s);
  const auto event = run.first_stop_event_after(below->received_ns - 50'000'000, 2s);
  const auto summary = run.stop_ur5_sim_and_summary();
  FaultRow row;
  row.fault = "waypoint 3 mm below the floor, verified hash";
  row.rule = event ? event->first + " (" + event->second + ")" : "none";
  row.standstill_ms = still ? ms_since(still->received_ns, below->received_ns) : -1;
  const bool r2 =
      event && (event->first == "R2_below_floor" || event->first == "R2_outside_corridor");
  row.pass = still && r2;
  row.note = "fault time: first state below the floor";
  lamina::faults::record_row(row);
  ASSERT_TRUE(still) << run.logs_tail();
  EXPECT_TRUE(r2) << (event ? event->first : "no event");
  (void)summary;
}

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  const int rc = RUN_ALL_TESTS();
  lamina::faults::print_table();
  return rc;
}
