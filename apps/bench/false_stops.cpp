// `lamina bench false-stops`: whole grinding runs with nothing wrong in them, at the thresholds
// the bench ships, and how often a safety monitor stops one anyway.
//   once:    the scene (whole_run.hpp: `lamina phantom`, bench_scene.py with the tracker's
//            0.25 mm noise, a box of 2 * box_half_mm across);
//   per run: the simulators and bench.yaml's components with nothing changed but the
//            simulators' addresses, `lamina operator box`, the plan, `lamina operator rearm
//            --monitors 2`, `lamina operator execute`; a run that does not complete is a false
//            stop, named by the first STOP a monitor logged after it was armed;
//   beside:  `busy_loops` threads spinning at normal priority for the whole bench (load).
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>

#include "bench.hpp"
#include "lamina/bench/false_stops.hpp"
#include "lamina/core/errors.hpp"
#include "whole_run.hpp"

namespace lamina::bench {

namespace {

using Clock = std::chrono::steady_clock;

struct RunResult {
  bool completed = false;
  std::string why;  // the stop, or what else went wrong
  double seconds = 0;
};

RunResult one_run(const FalseStopsBenchOptions& o, const WholeRunScene& scene,
                  const std::string& dir, int domain) {
  RunResult r;
  const auto t0 = Clock::now();
  WholeRunOptions wo;
  wo.split = o.split;
  wo.ur_interface = o.ur_interface;
  WholeRun run(scene, dir, domain, wo);
  if (!run.ok()) {
    r.why = run.error();
    return r;
  }
  if (run.wait_registered() != 0) {
    r.why =
        "no valid registration from the base marker record (" + dir + "/registration_echo.jsonl)";
    return r;
  }
  if (run.send_box() != 0) {
    r.why = "the box was not taken (" + dir + "/operator_box.log)";
    return r;
  }
  const std::string plan = run.wait_plan_hash();
  if (plan.empty()) {
    r.why = "no verified plan (" + dir + ")";
    return r;
  }
  if (run.rearm() != 0) {
    r.why = "the monitors did not arm: " + read_text(dir + "/rearm.log").substr(0, 300);
    return r;
  }
  const int rc = run.execute(plan);
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  r.completed = rc == 0;
  if (!r.completed) {
    r.why = run.first_stop_after_armed();
    if (r.why.empty())
      r.why = "not completed, no monitor stop: " + read_text(dir + "/execute.log").substr(0, 300);
  }
  return r;
}

}  // namespace

int run_bench_false_stops(const FalseStopsBenchOptions& o, std::ostream& out, std::ostream& err) {
  check_ur_interface(o.ur_interface);
  const std::string dir = o.out.empty() ? (std::filesystem::temp_directory_path() /
                                           ("lamina_bench_false_stops_" + std::to_string(getpid())))
                                              .string()
                                        : o.out;
  WholeRunScene scene;
  try {
    scene = make_scene(dir, o.box_half_mm);
    print(out, "lamina bench false-stops: the lab's robot registration by touch first (%s)\n",
          (dir + "/lab_registration").c_str());
    register_robot_by_touch(scene, 1 + static_cast<int>((getpid() + 100) % 200), o.ur_interface);
  } catch (const core::Error& e) {
    err << "bench false-stops: " << e.what() << "\n";
    return 1;
  }
  BusyLoops busy(o.busy_loops);
  print(out,
        "lamina bench false-stops: %d run(s), %s, adapter on %s, box %.0f x %.0f mm, %d busy "
        "loop(s) beside, bench.yaml's thresholds, tracker noise 0.25 mm; logs in %s\n",
        o.runs, o.split ? "one process per component" : "composed", o.ur_interface.c_str(),
        2 * o.box_half_mm, 2 * o.box_half_mm, o.busy_loops, dir.c_str());
  int completed = 0, false_stops = 0, other = 0;
  std::map<std::string, int> by_rule;
  for (int k = 0; k < o.runs; ++k) {
    const int domain = 1 + static_cast<int>((getpid() + k) % 200);
    const auto r = one_run(o, scene, dir + "/run" + std::to_string(k + 1), domain);
    if (r.completed) {
      ++completed;
      print(out, "  run %2d: completed in %.1f s\n", k + 1, r.seconds);
    } else if (r.why.rfind("STOP", 0) == 0) {
      ++false_stops;
      by_rule[stop_rule(r.why)]++;
      print(out, "  run %2d: FALSE STOP after %.1f s: %s\n", k + 1, r.seconds, r.why.c_str());
    } else {
      ++other;
      print(out, "  run %2d: did not run to the end: %s\n", k + 1, r.why.c_str());
    }
    // Each monitor's check loop over the run (its own scheduling under the load beside it).
    for (const auto& line : monitor_lateness(dir + "/run" + std::to_string(k + 1)))
      print(out, "          %s\n", line.c_str());
    out.flush();
  }
  busy.stop();
  print(out, "results: %d of %d runs completed, %d false stop(s) (%.0f %%), %d other failure(s)\n",
        completed, o.runs, false_stops, o.runs > 0 ? 100.0 * false_stops / o.runs : 0.0, other);
  for (const auto& [rule, n] : by_rule) print(out, "  %s: %d\n", rule.c_str(), n);
  return false_stops == 0 && other == 0 ? 0 : 1;
}

}  // namespace lamina::bench
