// One whole lab-bench run (apps/compositions/bench.yaml against the UR5 and NDI simulators as
// their own processes), deployed in one of three ways: every component in one process, one
// process per component, or the processes spread over several "PCs" (network namespaces, see
// tests/multihost). Used by the end-to-end and the multi-host tests, which compare the runs'
// plan hashes and final arm poses.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace lamina::testing {

// The phantom, the bench geometry (scripts/lib/bench_scene.py, noise-free tracker so that
// every run registers identically) and a small box over the lamina with 1 mm layers.
struct BenchScene {
  std::string dir, volume, box, T_robot_image, T_robot_tracker;
};
BenchScene make_bench_scene(const std::string& dir);

// Where each process runs. `who` is a component name of bench.yaml, "sim_ur5", "sim_ndi" or
// "console" (the operator commands and the echo probes of the test).
struct BenchDeployment {
  std::string tag;
  bool split = false;  // one `lamina run --only` process per component
  std::string profile = "loopback";
  // argv prefix that starts a process on `who`'s PC (e.g. `ip netns exec ...`); empty: here.
  std::function<std::vector<std::string>(const std::string& who)> on_host;
  // Environment for every DDS process (e.g. ROS_DISCOVERY_SERVER=...).
  std::vector<std::string> env;
  // Extra `--set` overrides for the composition.
  std::vector<std::string> sets;
  // Composed runs: record the whole domain from inside the bench process (`lamina run --record`).
  std::string record_path;
  // The UR5 simulator writes the bone left after grinding here when the run ends.
  std::string save_volume_path;
  // Runs while the arm grinds (after the program's first waypoint), e.g. to pull a cable.
  std::function<void()> during_motion;
};

struct BenchOutcome {
  std::string dir;
  int execute_rc = -1;
  std::string plan_hash;
  std::string state;  // final MotionStatus: completed | stopped | ...
  Eigen::Vector3d final_tcp_m = Eigen::Vector3d::Constant(std::nan(""));
  double final_tcp_speed_m_s = std::nan("");
  double during_motion_to_end_s = std::nan("");  // from during_motion's return to the execute's end
  std::vector<std::string> overrides;            // the `--set` values the composition ran with
};

BenchOutcome run_bench(const BenchScene& scene, const BenchDeployment& deployment);

// Every component of bench.yaml.
const std::vector<std::string>& bench_components();

}  // namespace lamina::testing
