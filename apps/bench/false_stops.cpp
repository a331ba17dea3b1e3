// `lamina bench false-stops`: whole grinding runs with nothing wrong in them, at the thresholds
// the bench ships, and how often a safety monitor stops one anyway.
//   once:    `lamina phantom`, `scripts/lib/bench_scene.py` (the tracker's 0.25 mm noise, the
//            scene's true transforms: only the simulators and the registration's given
//            T_robot_tracker use them, as in the demo), a box of 2 * box_half_mm across;
//   per run: `lamina sim ur5` (grinding the phantom), `lamina sim ndi`, `lamina run
//            apps/compositions/bench.yaml` with nothing changed but the simulators' addresses,
//            `lamina operator box`, the plan, `lamina operator rearm --monitors 2`, `lamina
//            operator execute`; a run that does not complete is a false stop, named by the
//            first STOP a monitor logged after it was armed;
//   beside:  `busy_loops` threads spinning at normal priority for the whole bench (load).
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "bench.hpp"
#include "lamina/bench/false_stops.hpp"
#include "lamina/core/child_process.hpp"
#include "lamina/core/errors.hpp"

namespace lamina::bench {

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The first line of `path` that parses as a JSON object with `key`, waiting up to `timeout`.
std::optional<nlohmann::json> wait_json(const std::string& path, const std::string& key,
                                        std::chrono::milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (Clock::now() < until) {
    std::istringstream in(read_text(path));
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] != '{') continue;
      try {
        auto j = nlohmann::json::parse(line);
        if (j.contains(key)) return j;
      } catch (const nlohmann::json::exception&) {}
    }
    std::this_thread::sleep_for(50ms);
  }
  return std::nullopt;
}

int run_to_end(const std::vector<std::string>& argv, const std::string& log,
               std::chrono::milliseconds timeout) {
  core::ChildProcess p(argv, log);
  return p.wait(timeout).value_or(-1);
}

std::string fmt_number(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

// The first "STOP" a monitor logged after its last "ARMED" line in the composed log: the rule in
// brackets and the message, or empty when none.
std::string first_stop_after_armed(const std::string& log_text) {
  std::istringstream in(log_text);
  std::string line, found;
  bool armed = false;
  while (std::getline(in, line)) {
    const bool monitor = line.find("[monitor") != std::string::npos;
    if (!monitor) continue;
    if (line.find("ARMED by operator") != std::string::npos) {
      armed = true;
      found.clear();
      continue;
    }
    if (armed && found.empty() && line.find("] STOP") != std::string::npos) {
      const auto at = line.find("STOP");
      found = line.substr(at, 200);
    }
  }
  return found;
}

struct RunResult {
  bool completed = false;
  std::string why;  // the stop, or what else went wrong
  double seconds = 0;
};

RunResult one_run(const FalseStopsBenchOptions& o, const std::string& exe, const std::string& root,
                  const std::string& dir, const std::string& scene_dir,
                  const std::vector<double>& T_robot_image, const std::string& T_robot_tracker,
                  int domain) {
  RunResult r;
  const auto t0 = Clock::now();
  std::filesystem::create_directories(dir);
  std::vector<std::string> sim_args = {exe,
                                       "sim",
                                       "ur5",
                                       "--volume",
                                       scene_dir + "/ph/phantom.nrrd",
                                       "--start-running",
                                       "--port-base",
                                       "0",
                                       "--T-robot-image"};
  for (double v : T_robot_image) sim_args.push_back(fmt_number(v));
  core::ChildProcess ur5(sim_args, dir + "/sim_ur5.log");
  core::ChildProcess ndi(
      {exe, "sim", "ndi", "--scene", scene_dir + "/ndi_scene.json", "--link", dir + "/ndi0"},
      dir + "/sim_ndi.log");
  const auto ports = wait_json(dir + "/sim_ur5.log", "rtde_port", 30s);
  if (!ports || !std::filesystem::exists(dir + "/ndi0")) {
    r.why = "the simulators did not start (" + dir + ")";
    return r;
  }
  const bool rtde = o.ur_interface == "rtde";
  const std::string dash = std::to_string((*ports)["dashboard_port"].get<int>());
  const std::string script_port =
      std::to_string((*ports)[rtde ? "secondary_port" : "rt_port"].get<int>());
  const std::string d = std::to_string(domain);
  std::vector<std::string> sets = {
      "volume.path=" + scene_dir + "/ph/phantom.nrrd",
      "ur5.interface=" + o.ur_interface,
      "ur5.rtde_port=" + std::to_string((*ports)["rtde_port"].get<int>()),
      "ur5.rt_port=" + std::to_string((*ports)["rt_port"].get<int>()),
      "ur5.script_port=" + script_port,
      "ur5.dashboard_port=" + dash,
      "monitor.dashboard_port=" + dash,
      "monitor_backup.dashboard_port=" + dash,
      "tracker.device=" + dir + "/ndi0",
      "registration.T_robot_tracker=" + T_robot_tracker};
  std::vector<core::ChildProcess> components;
  const std::vector<std::string> names =
      o.split ? std::vector<std::string>{"volume", "roi",     "sampler", "registration",  "planner",
                                         "ur5",    "tracker", "monitor", "monitor_backup"}
              : std::vector<std::string>{""};
  for (const auto& name : names) {
    std::vector<std::string> argv = {
        exe, "run", root + "/apps/compositions/bench.yaml", "--domain", d, "--log-level", "info"};
    if (!name.empty()) argv.insert(argv.end(), {"--only", name});
    for (const auto& s : sets) argv.insert(argv.end(), {"--set", s});
    components.emplace_back(argv, dir + "/" + (name.empty() ? "bench" : name) + ".log");
  }
  auto tool = [&](std::vector<std::string> args, const std::string& log,
                  std::chrono::milliseconds timeout) {
    args.insert(args.begin(), exe);
    args.insert(args.end(), {"--domain", d});
    return run_to_end(args, dir + "/" + log, timeout);
  };
  auto logs = [&] {
    std::string all;
    for (const auto& c : components) all += read_text(c.log_path());
    return all;
  };
  if (tool({"operator", "box", scene_dir + "/box_small.json", "--revision", "1", "--timeout", "90"},
           "operator_box.log", 120s) != 0) {
    r.why = "the box was not taken (" + dir + "/operator_box.log)";
    return r;
  }
  if (tool({"echo", "lamina/planner/path", "--type", "lamina::GrindingPath", "--qos", "latched",
            "--count", "1", "--timeout", "90"},
           "path.jsonl", 120s) != 0) {
    r.why = "no plan (" + dir + ")";
    return r;
  }
  if (tool({"operator", "rearm", "--monitors", "2", "--timeout", "30"}, "rearm.log", 60s) != 0) {
    r.why = "the monitors did not arm: " + read_text(dir + "/rearm.log").substr(0, 300);
    return r;
  }
  const int rc =
      tool({"operator", "execute", "--timeout", "120", "--status-out", dir + "/status.json"},
           "execute.log", 300s);
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  r.completed = rc == 0;
  if (!r.completed) {
    r.why = first_stop_after_armed(logs());
    if (r.why.empty())
      r.why = "not completed, no monitor stop: " + read_text(dir + "/execute.log").substr(0, 300);
  }
  for (auto& c : components) c.terminate();
  for (auto& c : components) c.wait(10s);
  ndi.terminate();
  ur5.terminate();
  ndi.wait(5s);
  ur5.wait(10s);
  return r;
}

}  // namespace

int run_bench_false_stops(const FalseStopsBenchOptions& o, std::ostream& out, std::ostream& err) {
  if (o.ur_interface != "rtde" && o.ur_interface != "realtime")
    throw core::InvalidArgument("--ur-interface must be rtde or realtime, got '" + o.ur_interface +
                                "'");
  const std::string exe = core::self_executable();
  const std::string root = LAMINA_SOURCE_DIR;
  const std::string dir = o.out.empty() ? (std::filesystem::temp_directory_path() /
                                           ("lamina_bench_false_stops_" + std::to_string(getpid())))
                                              .string()
                                        : o.out;
  std::filesystem::create_directories(dir);
  if (run_to_end({exe, "phantom", "--out", dir + "/ph"}, dir + "/phantom.log", 120s) != 0 ||
      run_to_end({"/usr/bin/python3", root + "/scripts/lib/bench_scene.py",
                  dir + "/ph/ground_truth.json", dir + "/ph/box.json", "--out-dir", dir},
                 dir + "/scene.log", 60s) != 0) {
    err << "bench false-stops: the phantom or the scene could not be made; logs in " << dir << "\n";
    return 1;
  }
  auto box = nlohmann::json::parse(read_text(dir + "/ph/box.json"));
  for (int axis = 0; axis < 2; ++axis) {
    auto& b = box["bounds_mm"];
    const double c = (b[2 * axis].get<double>() + b[2 * axis + 1].get<double>()) / 2;
    b[2 * axis] = c - o.box_half_mm;
    b[2 * axis + 1] = c + o.box_half_mm;
  }
  std::ofstream(dir + "/box_small.json") << box.dump(1);
  const auto scene = nlohmann::json::parse(read_text(dir + "/bench.json"));
  const auto T_robot_image = scene.at("T_robot_image_true_row_major").get<std::vector<double>>();
  const std::string T_robot_tracker = scene.at("T_robot_tracker").dump();

  std::atomic<bool> spinning{true};
  std::vector<std::thread> busy;
  for (int i = 0; i < o.busy_loops; ++i) {
    busy.emplace_back([&spinning] {
      volatile std::uint64_t n = 0;
      while (spinning.load(std::memory_order_relaxed)) n = n + 1;
    });
  }
  print(out,
        "lamina bench false-stops: %d run(s), %s, adapter on %s, box %.0f x %.0f mm, %d busy "
        "loop(s) beside, bench.yaml's thresholds, tracker noise 0.25 mm; logs in %s\n",
        o.runs, o.split ? "one process per component" : "composed", o.ur_interface.c_str(),
        2 * o.box_half_mm, 2 * o.box_half_mm, o.busy_loops, dir.c_str());
  int completed = 0, false_stops = 0, other = 0;
  std::map<std::string, int> by_rule;
  for (int k = 0; k < o.runs; ++k) {
    const int domain = 1 + static_cast<int>((getpid() + k) % 200);
    const auto r = one_run(o, exe, root, dir + "/run" + std::to_string(k + 1), dir, T_robot_image,
                           T_robot_tracker, domain);
    if (r.completed) {
      ++completed;
      print(out, "  run %2d: completed in %.1f s\n", k + 1, r.seconds);
    } else if (r.why.rfind("STOP", 0) == 0) {
      ++false_stops;
      const auto open = r.why.find('['), close = r.why.find(']');
      by_rule[open != std::string::npos && close != std::string::npos
                  ? r.why.substr(open + 1, close - open - 1)
                  : r.why]++;
      print(out, "  run %2d: FALSE STOP after %.1f s: %s\n", k + 1, r.seconds, r.why.c_str());
    } else {
      ++other;
      print(out, "  run %2d: did not run to the end: %s\n", k + 1, r.why.c_str());
    }
    out.flush();
  }
  spinning = false;
  for (auto& t : busy) t.join();
  print(out, "results: %d of %d runs completed, %d false stop(s) (%.0f %%), %d other failure(s)\n",
        completed, o.runs, false_stops, o.runs > 0 ? 100.0 * false_stops / o.runs : 0.0, other);
  for (const auto& [rule, n] : by_rule) print(out, "  %s: %d\n", rule.c_str(), n);
  return false_stops == 0 && other == 0 ? 0 : 1;
}

}  // namespace lamina::bench
