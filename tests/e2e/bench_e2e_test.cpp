// The lab bench end to end (issue 11): the same composition (apps/compositions/bench.yaml) run
// with every component in one process and with one process per component (`--only`), against
// the UR5 and NDI simulators as their own processes, on loopback DDS. Both must give the same
// verified plan (hash) and leave the arm at the same final pose, and the plan must complete.
// The tracker is noise-free here so that both runs register identically (with noise each run
// averages other frames and the hash would rightly differ).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "process.hpp"

using namespace std::chrono_literals;
using lamina::testing::ChildProcess;

namespace {

const char* const kComponents[] = {"volume", "roi", "sampler", "registration", "planner", "ur5", "tracker", "monitor", "monitor_backup"};

std::optional<nlohmann::json> first_json_with(const std::string& text, const std::string& key) {
  std::istringstream is(text);
  for (std::string line; std::getline(is, line);) {
    if (line.empty() || line[0] != '{') continue;
    try {
      auto j = nlohmann::json::parse(line);
      if (j.contains(key)) return j;
    } catch (const nlohmann::json::parse_error&) {
    }
  }
  return std::nullopt;
}

struct Scene {
  std::string dir, volume, box, T_robot_image, T_robot_tracker;
};

Scene make_scene(const std::string& dir) {
  Scene s;
  s.dir = dir;
  ChildProcess ph({LAMINA_EXE, "phantom", "--out", dir + "/ph"}, dir + "/phantom.log");
  EXPECT_EQ(ph.wait(120s), 0) << ph.log();
  ChildProcess scene({"/usr/bin/python3", std::string(LAMINA_SOURCE_DIR) + "/scripts/lib/bench_scene.py", dir + "/ph/ground_truth.json",
                      dir + "/ph/box.json", "--out-dir", dir, "--noise-mm", "0"},
                     dir + "/scene.log");
  EXPECT_EQ(scene.wait(30s), 0) << scene.log();
  // A smaller box over the same lamina (y from -2.5 to 2.5 mm in box coordinates) and 1 mm
  // layers keep each run short.
  auto box = nlohmann::json::parse(lamina::testing::read_file(dir + "/ph/box.json"));
  box["bounds_mm"][2] = -2.5;
  box["bounds_mm"][3] = 2.5;
  s.box = dir + "/small_box.json";
  std::ofstream(s.box) << box.dump(1);
  s.volume = dir + "/ph/phantom.nrrd";
  const auto bench = nlohmann::json::parse(lamina::testing::read_file(dir + "/bench.json"));
  for (double v : bench.at("T_robot_image_true_row_major")) s.T_robot_image += (s.T_robot_image.empty() ? "" : " ") + std::to_string(v);
  s.T_robot_tracker = bench.at("T_robot_tracker").dump();
  return s;
}

struct Outcome {
  int execute_rc = -1;
  std::string plan_hash;
  std::string state;
  Eigen::Vector3d final_tcp_m = Eigen::Vector3d::Constant(std::nan(""));
};

Outcome run_bench(const Scene& sc, const std::string& tag, bool split) {
  Outcome out;
  const std::string d = sc.dir + "/" + tag;
  std::filesystem::create_directories(d);
  const int domain = lamina::testing::test_domain("e2e-" + tag);
  const std::string dom = std::to_string(domain);
  std::istringstream T(sc.T_robot_image);
  std::vector<std::string> ur5_args = {LAMINA_EXE, "sim", "ur5", "--volume", sc.volume, "--start-running", "--port-base", "0", "--T-robot-image"};
  for (std::string v; T >> v;) ur5_args.push_back(v);
  ChildProcess ur5(ur5_args, d + "/ur5.log");
  ChildProcess ndi({LAMINA_EXE, "sim", "ndi", "--scene", sc.dir + "/ndi_scene.json", "--link", d + "/ndi0"}, d + "/ndi.log");
  std::optional<nlohmann::json> ports;
  for (int i = 0; i < 200 && !(ports = first_json_with(ur5.log(), "rt_port")); ++i) std::this_thread::sleep_for(50ms);
  EXPECT_TRUE(ports) << ur5.log();
  if (!ports) return out;
  for (int i = 0; i < 200 && !std::filesystem::exists(d + "/ndi0"); ++i) std::this_thread::sleep_for(50ms);
  std::vector<std::string> common{"--domain", dom,
                                     "--set", "volume.path=" + sc.volume,
                                     "--set", "ur5.rt_port=" + std::to_string((*ports)["rt_port"].get<int>()),
                                     "--set", "ur5.dashboard_port=" + std::to_string((*ports)["dashboard_port"].get<int>()),
                                     "--set", "monitor.dashboard_port=" + std::to_string((*ports)["dashboard_port"].get<int>()),
                                     "--set", "monitor_backup.dashboard_port=" + std::to_string((*ports)["dashboard_port"].get<int>()),
                                     "--set", "tracker.device=" + d + "/ndi0",
                                     "--set", "registration.T_robot_tracker=" + sc.T_robot_tracker,
                                     "--set", "planner.layer_mm=1.0",
                                     "--set", "planner.scallop_mm=0"};
  // This test is about deployments giving the same plan and motion; the monitors' timing is
  // tested on its own (tests/safety, tests/faults). Loose stream timeouts keep a loaded CI VM's
  // stalls (seen up to 235 ms) from stopping the run.
  for (const char* m : {"monitor", "monitor_backup"}) {
    for (const std::string p : {"state_timeout_periods=500", "state_deadline_ms=1100", "marker_timeout_ms=2000", "heartbeat_timeout_ms=3000"}) {
      common.push_back("--set");
      common.push_back(std::string(m) + "." + p);
    }
  }
  std::vector<ChildProcess> system;
  const std::string yaml = std::string(LAMINA_SOURCE_DIR) + "/apps/compositions/bench.yaml";
  if (split) {
    for (const char* name : kComponents) {
      std::vector<std::string> a = {LAMINA_EXE, "run", yaml, "--only", name};
      a.insert(a.end(), common.begin(), common.end());
      system.emplace_back(a, d + "/" + name + ".log");
    }
  } else {
    std::vector<std::string> a = {LAMINA_EXE, "run", yaml};
    a.insert(a.end(), common.begin(), common.end());
    system.emplace_back(a, d + "/bench.log");
  }
  ChildProcess path_echo({LAMINA_EXE, "echo", "lamina/planner/path", "--domain", dom, "--count", "1", "--timeout", "90"}, d + "/path.jsonl");
  // The registration needs the volume and 20 tracker frames; the box goes to roi and sampler.
  ChildProcess box({LAMINA_EXE, "operator", "box", sc.box, "--domain", dom, "--timeout", "60", "--quiet"}, d + "/box.log");
  EXPECT_EQ(box.wait(90s), 0) << box.log();
  EXPECT_EQ(path_echo.wait(90s), 0) << path_echo.log();
  if (auto p = first_json_with(path_echo.log(), "plan_hash")) {
    out.plan_hash = (*p)["plan_hash"].get<std::string>();
    EXPECT_TRUE((*p)["verified"].get<bool>()) << "the plan was refused";
  }
  ChildProcess rearm({LAMINA_EXE, "operator", "rearm", "--monitors", "2", "--domain", dom, "--timeout", "30"}, d + "/rearm.log");
  EXPECT_EQ(rearm.wait(60s), 0) << rearm.log();
  std::this_thread::sleep_for(500ms);
  ChildProcess exec({LAMINA_EXE, "operator", "execute", "--domain", dom, "--plan-hash", out.plan_hash, "--timeout", "60", "--status-out",
                     d + "/status.json"},
                    d + "/execute.log");
  const auto rc = exec.wait(240s);
  out.execute_rc = rc ? *rc : -1;
  if (std::filesystem::exists(d + "/status.json")) {
    out.state = nlohmann::json::parse(lamina::testing::read_file(d + "/status.json")).at("state").get<std::string>();
  }
  ChildProcess state_echo({LAMINA_EXE, "echo", "lamina/robot/state", "--domain", dom, "--count", "1", "--timeout", "20"}, d + "/state.jsonl");
  EXPECT_EQ(state_echo.wait(30s), 0) << state_echo.log();
  if (auto s = first_json_with(state_echo.log(), "tcp_position_m")) {
    const auto& p = (*s)["tcp_position_m"];
    out.final_tcp_m = Eigen::Vector3d(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
  }
  for (auto& c : system) c.terminate();
  for (auto& c : system) c.wait(15s);
  return out;
}

}  // namespace

TEST(BenchEndToEnd, ComposedAndOneProcessPerComponentGiveTheSamePlanAndTheSameArmPose) {
  const auto dir = lamina::testing::temp_dir("e2e-bench");
  const Scene sc = make_scene(dir);
  const Outcome composed = run_bench(sc, "composed", false);
  ASSERT_EQ(composed.execute_rc, 0) << "composed run: " << composed.state << "\n" << lamina::testing::read_file(dir + "/composed/execute.log");
  const Outcome split = run_bench(sc, "split", true);
  ASSERT_EQ(split.execute_rc, 0) << "split run: " << split.state << "\n" << lamina::testing::read_file(dir + "/split/execute.log");
  EXPECT_EQ(composed.state, "completed");
  EXPECT_EQ(split.state, "completed");
  ASSERT_FALSE(composed.plan_hash.empty());
  EXPECT_EQ(composed.plan_hash, split.plan_hash) << "the same inputs planned differently";
  EXPECT_LT((composed.final_tcp_m - split.final_tcp_m).norm(), 1e-6) << "final TCP " << composed.final_tcp_m.transpose() << " vs "
                                                                       << split.final_tcp_m.transpose();
}
