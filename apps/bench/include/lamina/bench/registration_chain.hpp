// `lamina bench registration-chain`: the registration chain over many seeds, its predicted TRE
// (error_budget.hpp, as the registration component computes it) against the TRE observed
// against the truth, stage by stage, at the lamina's target.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>

namespace lamina::bench {

struct RegistrationChainBenchOptions {
  int runs = 200;
  std::uint64_t seed = 1;
  double tracker_noise_mm = 0.25;    // per marker and frame, 3-D RMS (Polaris Vicra)
  double rotation_noise_deg = 0.03;  // per marker and frame, 3-D RMS
  double touch_noise_mm = 0.1;       // per tangent axis, fixed per touch (the NDI simulator's)
  std::string json_out;              // the figures as JSON
  // > 0: fail (exit 1) unless the chain's predicted / observed TRE is within 1 +/- this.
  double require_within = 0;
  // A bench scene (scripts/lib/bench_scene.py's folder: bench.json, phantom/phantom.nrrd,
  // phantom/box.json): the world is taken from it, and the first `margin_runs` registrations
  // each plan the box at C_m 0.5 and grind it on the simulator's model (grinding-sweep, the true
  // T_robot_image): the achieved margin's mean and spread over registrations.
  std::string scene_dir;
  int margin_runs = 0;
};

// 0 measured (every run's registrations accepted); 1 a run's registration refused, or the
// chain's prediction outside require_within.
int run_bench_registration_chain(const RegistrationChainBenchOptions& options, std::ostream& out,
                                 std::ostream& err);

}  // namespace lamina::bench
