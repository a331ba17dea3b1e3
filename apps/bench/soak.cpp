// `lamina bench soak`: the bench kept up, the same plan ground again and again.
//   the scene and the processes of whole_run.hpp, composed, `lamina run --record`;
//   per run: `lamina operator rearm --monitors 2`, `lamina operator execute` of the verified
//            plan (a run that does not complete is a false stop, named by the monitor's STOP;
//            then power on and go on), SIGHUP to the simulator (the bone restored), and every
//            process's resident memory (VmRSS) and CPU time (utime + stime) from /proc;
//   at the end: the recorder's samples and the ones it could not store (`lamina run`'s line).
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "bench.hpp"
#include "lamina/bench/soak.hpp"
#include "lamina/core/errors.hpp"
#include "whole_run.hpp"

namespace lamina::bench {

namespace {

using Clock = std::chrono::steady_clock;

struct ProcSample {
  double rss_mib = 0;
  double cpu_s = 0;
};

ProcSample sample(pid_t pid) {
  ProcSample s;
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) s.rss_mib = std::stod(line.substr(6)) / 1024.0;
  }
  // /proc/PID/stat: fields 14 and 15 (utime, stime) in clock ticks, after the ")" of the name.
  const std::string stat = read_text("/proc/" + std::to_string(pid) + "/stat");
  const auto close = stat.rfind(')');
  if (close != std::string::npos) {
    std::istringstream in(stat.substr(close + 2));
    std::string field;
    double utime = 0, stime = 0;
    for (int i = 3; i <= 15 && in >> field; ++i) {
      if (i == 14) utime = std::stod(field);
      if (i == 15) stime = std::stod(field);
    }
    s.cpu_s = (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
  }
  return s;
}

}  // namespace

int run_bench_soak(const SoakBenchOptions& o, std::ostream& out, std::ostream& err) {
  check_ur_interface(o.ur_interface);
  const std::string dir = o.out.empty() ? (std::filesystem::temp_directory_path() /
                                           ("lamina_bench_soak_" + std::to_string(getpid())))
                                              .string()
                                        : o.out;
  WholeRunScene scene;
  try {
    scene = make_scene(dir, o.box_half_mm);
    print(out, "lamina bench soak: the lab's robot registration by touch first (%s)\n",
          (dir + "/lab_registration").c_str());
    register_robot_by_touch(scene, 1 + static_cast<int>((getpid() + 100) % 200), o.ur_interface);
  } catch (const core::Error& e) {
    err << "bench soak: " << e.what() << "\n";
    return 1;
  }
  BusyLoops busy(o.busy_loops);
  WholeRunOptions wo;
  wo.ur_interface = o.ur_interface;
  wo.record = dir + "/soak.db";
  const int domain = 1 + static_cast<int>(getpid() % 200);
  WholeRun run(scene, dir + "/run", domain, wo);
  std::string plan;
  if (!run.ok() || run.wait_registered() != 0 || run.send_box() != 0 ||
      (plan = run.wait_plan_hash()).empty()) {
    err << "bench soak: the bench did not come up to a verified plan: "
        << (run.ok() ? "see " + dir + "/run" : run.error()) << "\n";
    busy.stop();
    return 1;
  }
  print(out,
        "lamina bench soak: %.1f min, composed with the recorder, adapter on %s, box %.0f x %.0f "
        "mm, %d busy loop(s), bench.yaml's thresholds, tracker noise 0.25 mm; plan %s; logs in "
        "%s\n",
        o.minutes, o.ur_interface.c_str(), 2 * o.box_half_mm, 2 * o.box_half_mm, o.busy_loops,
        plan.c_str(), dir.c_str());
  const auto t0 = Clock::now();
  const auto until = t0 + std::chrono::duration<double>(o.minutes * 60.0);
  const auto processes = run.processes();
  std::map<std::string, ProcSample> first, last;
  int runs = 0, completed = 0, false_stops = 0;
  std::map<std::string, int> by_rule;
  while (Clock::now() < until) {
    ++runs;
    const auto start = Clock::now();
    std::string why;
    if (run.rearm() != 0) {
      why = "the monitors did not re-arm";
    } else if (run.execute(plan) == 0) {
      ++completed;
    } else {
      why = run.first_stop_after_armed();
      if (why.empty()) why = "not completed: " + read_text(dir + "/run/execute.log").substr(0, 200);
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    run.restore_bone();
    std::string mem;
    for (const auto& [name, pid] : processes) {
      const auto s = sample(pid);
      if (runs == 1) first[name] = s;
      last[name] = s;
      char item[96];
      std::snprintf(item, sizeof item, " %s %.0f MiB", name.c_str(), s.rss_mib);
      mem += item;
    }
    if (why.empty()) {
      print(out, "  run %3d at %5.1f min: completed in %.1f s;%s\n", runs,
            std::chrono::duration<double>(start - t0).count() / 60.0, seconds, mem.c_str());
    } else {
      ++false_stops;
      by_rule[stop_rule(why)]++;
      print(out, "  run %3d at %5.1f min: FALSE STOP after %.1f s: %s\n", runs,
            std::chrono::duration<double>(start - t0).count() / 60.0, seconds, why.c_str());
      // A power-off rule leaves the arm unpowered: power on again, as the surgeon would.
      core::ChildProcess power(
          {core::self_executable(), "operator", "power-on", "--domain", std::to_string(domain)},
          dir + "/run/power_on.log");
      power.wait(std::chrono::seconds(30));
      std::this_thread::sleep_for(std::chrono::seconds(1));
    }
    out.flush();
  }
  const double elapsed_s = std::chrono::duration<double>(Clock::now() - t0).count();
  run.stop();
  busy.stop();
  // `lamina run --record` reports what it stored, and what it could not, when it ends.
  std::string recorded = "no recorder summary in " + dir + "/run/bench.log";
  {
    std::istringstream in(read_text(dir + "/run/bench.log"));
    std::string line;
    while (std::getline(in, line))
      if (line.rfind("lamina run: recorded ", 0) == 0) recorded = line.substr(12);
  }
  print(out, "results: %d runs in %.1f min, %d completed, %d false stop(s)\n", runs,
        elapsed_s / 60.0, completed, false_stops);
  for (const auto& [rule, n] : by_rule) print(out, "  false stops on %s: %d\n", rule.c_str(), n);
  print(out, "  %-16s %12s %12s %10s %12s\n", "process", "RSS run 1", "RSS end", "growth",
        "CPU (% core)");
  bool grew = false;
  for (const auto& [name, pid] : processes) {
    const double growth = last[name].rss_mib - first[name].rss_mib;
    grew = grew || growth > o.rss_growth_limit_mib;
    print(out, "  %-16s %8.1f MiB %8.1f MiB %+6.1f MiB %11.1f\n", name.c_str(), first[name].rss_mib,
          last[name].rss_mib, growth, 100.0 * last[name].cpu_s / elapsed_s);
  }
  print(out, "  resident memory growth limit %.0f MiB per process: %s\n", o.rss_growth_limit_mib,
        grew ? "EXCEEDED" : "held");
  print(out, "  %s\n", recorded.c_str());
  // Each monitor's check loop over the whole soak (its own scheduling).
  for (const auto& line : monitor_lateness(dir + "/run")) print(out, "  %s\n", line.c_str());
  const bool dropped = recorded.find("(0 dropped)") == std::string::npos;
  return false_stops == 0 && !grew && !dropped && completed > 0 ? 0 : 1;
}

}  // namespace lamina::bench
