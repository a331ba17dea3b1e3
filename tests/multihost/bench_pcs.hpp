// The lab bench's processes on the three namespace PCs of the multi-host tests:
//   PC 0 "planning": volume, roi, sampler, registration, planner, and the console
//   PC 1 "tracker":  the NDI simulator and the tracker adapter
//   PC 2 "robot":    the UR5 simulator, the UR5 adapter and both safety monitors
#pragma once

#include <string>

#include "bench_run.hpp"
#include "netns.hpp"

namespace lamina::testing {

inline int bench_pc_of(const std::string& who) {
  if (who == "sim_ndi" || who == "tracker") return 1;
  if (who == "sim_ur5" || who == "ur5" || who == "monitor" || who == "monitor_backup") return 2;
  return 0;  // volume, roi, sampler, registration, planner, console
}

// One process per component, each started on its PC, DDS over the `lan` profile.
inline BenchDeployment bench_across_pcs(const NetnsLab& lab, const std::string& tag) {
  BenchDeployment d;
  d.tag = tag;
  d.split = true;
  d.profile = "lan";
  d.on_host = [&lab](const std::string& who) { return lab.exec_in(bench_pc_of(who)); };
  return d;
}

}  // namespace lamina::testing
