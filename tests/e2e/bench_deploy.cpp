#include "bench_deploy.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "process.hpp"

using namespace std::chrono_literals;

namespace lamina::testing {

namespace {

std::optional<nlohmann::json> first_json_with(const std::string& text, const std::string& key) {
  std::istringstream is(text);
  for (std::string line; std::getline(is, line);) {
    if (line.empty() || line[0] != '{') continue;
    try {
      auto j = nlohmann::json::parse(line);
      if (j.contains(key)) return j;
    } catch (const nlohmann::json::parse_error&) {}
  }
  return std::nullopt;
}

bool wait_file_contains(const std::string& path, const std::string& needle,
                        std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (read_file(path).find(needle) != std::string::npos) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

}  // namespace

const std::vector<std::string>& bench_components() {
  static const std::vector<std::string> names = {"volume",       "roi",     "sampler",
                                                 "registration", "planner", "ur5",
                                                 "tracker",      "monitor", "monitor_backup"};
  return names;
}

BenchScene make_bench_scene(const std::string& dir) {
  BenchScene s;
  s.dir = dir;
  ChildProcess ph({LAMINA_EXE, "phantom", "--out", dir + "/ph"}, dir + "/phantom.log");
  EXPECT_EQ(ph.wait(120s), 0) << ph.log();
  ChildProcess scene(
      {"/usr/bin/python3", std::string(LAMINA_SOURCE_DIR) + "/scripts/lib/bench_scene.py",
       dir + "/ph/ground_truth.json", dir + "/ph/box.json", "--out-dir", dir, "--noise-mm", "0"},
      dir + "/scene.log");
  EXPECT_EQ(scene.wait(30s), 0) << scene.log();
  // A smaller box over the same lamina (y from -2.5 to 2.5 mm in box coordinates) and 1 mm
  // layers keep each run short.
  auto box = nlohmann::json::parse(read_file(dir + "/ph/box.json"));
  box["bounds_mm"][2] = -2.5;
  box["bounds_mm"][3] = 2.5;
  s.box = dir + "/small_box.json";
  std::ofstream(s.box) << box.dump(1);
  s.volume = dir + "/ph/phantom.nrrd";
  const auto bench = nlohmann::json::parse(read_file(dir + "/bench.json"));
  for (double v : bench.at("T_robot_image_true_row_major"))
    s.T_robot_image += (s.T_robot_image.empty() ? "" : " ") + std::to_string(v);
  s.T_robot_tracker = bench.at("T_robot_tracker").dump();
  return s;
}

BenchOutcome run_bench(const BenchScene& sc, const BenchDeployment& dep) {
  BenchOutcome out;
  const std::string d = sc.dir + "/" + dep.tag;
  out.dir = d;
  std::filesystem::create_directories(d);
  const int domain = test_domain("e2e-" + dep.tag);
  const std::string dom = std::to_string(domain);
  // argv for `who`: its PC's prefix, then the DDS environment, then the command.
  auto on = [&](const std::string& who, std::vector<std::string> argv, bool dds) {
    std::vector<std::string> a = dep.on_host ? dep.on_host(who) : std::vector<std::string>{};
    if (dds && !dep.env.empty()) {
      a.push_back("/usr/bin/env");
      a.insert(a.end(), dep.env.begin(), dep.env.end());
    }
    a.insert(a.end(), argv.begin(), argv.end());
    return a;
  };
  std::istringstream T(sc.T_robot_image);
  std::vector<std::string> ur5_args = {
      LAMINA_EXE,        "sim",         "ur5", "--volume",  sc.volume,
      "--start-running", "--port-base", "0",   "--verbose", "--T-robot-image"};
  for (std::string v; T >> v;) ur5_args.push_back(v);
  if (!dep.save_volume_path.empty())
    ur5_args.insert(ur5_args.end(), {"--save-volume", dep.save_volume_path});
  ChildProcess ur5(on("sim_ur5", ur5_args, false), d + "/sim_ur5.log");
  ChildProcess ndi(
      on("sim_ndi",
         {LAMINA_EXE, "sim", "ndi", "--scene", sc.dir + "/ndi_scene.json", "--link", d + "/ndi0"},
         false),
      d + "/sim_ndi.log");
  std::optional<nlohmann::json> ports;
  for (int i = 0; i < 200 && !(ports = first_json_with(ur5.log(), "rt_port")); ++i)
    std::this_thread::sleep_for(50ms);
  EXPECT_TRUE(ports) << ur5.log();
  if (!ports) return out;
  for (int i = 0; i < 200 && !std::filesystem::exists(d + "/ndi0"); ++i)
    std::this_thread::sleep_for(50ms);
  const std::string dashboard = std::to_string((*ports)["dashboard_port"].get<int>());
  std::vector<std::string> common{
      "--domain",  dom,
      "--profile", dep.profile,
      "--set",     "volume.path=" + sc.volume,
      "--set",     "ur5.rt_port=" + std::to_string((*ports)["rt_port"].get<int>()),
      "--set",     "ur5.dashboard_port=" + dashboard,
      "--set",     "monitor.dashboard_port=" + dashboard,
      "--set",     "monitor_backup.dashboard_port=" + dashboard,
      "--set",     "tracker.device=" + d + "/ndi0",
      "--set",     "registration.T_robot_tracker=" + sc.T_robot_tracker,
      "--set",     "planner.layer_mm=1.0",
      "--set",     "planner.scallop_mm=0"};
  // These runs are about deployments giving the same plan and motion; the monitors' timing is
  // tested on its own (tests/safety, tests/faults). Loose stream timeouts keep a loaded CI VM's
  // stalls (seen up to 235 ms) from stopping the run.
  for (const char* m : {"monitor", "monitor_backup"}) {
    for (const std::string p : {"state_timeout_periods=500", "state_deadline_ms=1100",
                                "marker_timeout_ms=2000", "heartbeat_timeout_ms=3000"}) {
      common.push_back("--set");
      common.push_back(std::string(m) + "." + p);
    }
  }
  for (const auto& s : dep.sets) {
    common.push_back("--set");
    common.push_back(s);
  }
  for (std::size_t i = 0; i + 1 < common.size(); ++i) {
    if (common[i] == "--set") out.overrides.push_back(common[i + 1]);
  }
  std::vector<ChildProcess> system;
  const std::string yaml = std::string(LAMINA_SOURCE_DIR) + "/apps/compositions/bench.yaml";
  if (dep.split) {
    for (const auto& name : bench_components()) {
      std::vector<std::string> a = {LAMINA_EXE, "run", yaml, "--only", name};
      a.insert(a.end(), common.begin(), common.end());
      system.emplace_back(on(name, a, true), d + "/" + name + ".log");
    }
  } else {
    std::vector<std::string> a = {LAMINA_EXE, "run", yaml};
    a.insert(a.end(), common.begin(), common.end());
    if (!dep.record_path.empty()) a.insert(a.end(), {"--record", dep.record_path});
    system.emplace_back(on("bench", a, true), d + "/bench.log");
  }
  // The probes name their types: a discovery-server client never hears of a writer on a topic
  // it does not use, so `lamina echo` cannot learn the type from discovery there.
  auto console = [&](std::vector<std::string> argv) {
    argv.insert(argv.end(), {"--domain", dom, "--profile", dep.profile});
    return on("console", argv, true);
  };
  ChildProcess path_echo(
      console({LAMINA_EXE, "echo", "lamina/planner/path", "--type", "lamina::GrindingPath", "--qos",
               "latched", "--count", "1", "--timeout", "120"}),
      d + "/path.jsonl");
  // The registration needs the volume and 20 tracker frames; the box goes to roi and sampler.
  ChildProcess box(console({LAMINA_EXE, "operator", "box", sc.box, "--timeout", "90", "--quiet"}),
                   d + "/box.log");
  EXPECT_EQ(box.wait(120s), 0) << box.log();
  EXPECT_EQ(path_echo.wait(120s), 0) << path_echo.log();
  if (auto p = first_json_with(path_echo.log(), "plan_hash")) {
    out.plan_hash = (*p)["plan_hash"].get<std::string>();
    EXPECT_TRUE((*p)["verified"].get<bool>()) << "the plan was refused";
  }
  ChildProcess rearm(
      console({LAMINA_EXE, "operator", "rearm", "--monitors", "2", "--timeout", "30"}),
      d + "/rearm.log");
  EXPECT_EQ(rearm.wait(60s), 0) << rearm.log();
  std::this_thread::sleep_for(500ms);
  ChildProcess exec(console({LAMINA_EXE, "operator", "execute", "--plan-hash", out.plan_hash,
                             "--timeout", "60", "--status-out", d + "/status.json"}),
                    d + "/execute.log");
  std::chrono::steady_clock::time_point after_during{};
  if (dep.during_motion) {
    // The program reports each waypoint it reaches (textmsg, logged by the simulator).
    EXPECT_TRUE(wait_file_contains(d + "/sim_ur5.log", "textmsg: lamina:wp:10\n", 90s))
        << "the arm never started grinding";
    dep.during_motion();
    after_during = std::chrono::steady_clock::now();
  }
  const auto rc = exec.wait(240s);
  out.execute_rc = rc ? *rc : -1;
  if (dep.during_motion)
    out.during_motion_to_end_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - after_during).count();
  if (std::filesystem::exists(d + "/status.json")) {
    out.state = nlohmann::json::parse(read_file(d + "/status.json")).at("state").get<std::string>();
  }
  // The arm's final pose and speed, a second after the end (a stopping arm has settled).
  std::this_thread::sleep_for(1s);
  ChildProcess state_echo(console({LAMINA_EXE, "echo", "lamina/robot/state", "--type",
                                   "lamina::RobotState", "--count", "1", "--timeout", "20"}),
                          d + "/state.jsonl");
  EXPECT_EQ(state_echo.wait(30s), 0) << state_echo.log();
  if (auto s = first_json_with(state_echo.log(), "tcp_position_m")) {
    const auto& p = (*s)["tcp_position_m"];
    out.final_tcp_m = Eigen::Vector3d(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
    const auto& v = (*s)["tcp_speed_m_s"];
    out.final_tcp_speed_m_s =
        Eigen::Vector3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>()).norm();
  }
  for (auto& c : system) c.terminate();
  for (auto& c : system) c.wait(15s);
  if (!dep.save_volume_path.empty()) {
    ur5.terminate();  // writes the ground volume on the way out
    EXPECT_TRUE(ur5.wait(60s).has_value()) << ur5.log();
  }
  return out;
}

}  // namespace lamina::testing
