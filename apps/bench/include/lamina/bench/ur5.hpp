// `lamina bench ur5`: UR5 simulator tick jitter and the adapter's receive -> decode -> publish
// latency.
#pragma once

#include <array>
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace lamina::bench {

struct Ur5BenchOptions {
  double duration_s = 10.0;
  std::string version = "5.11";
  int domain = -1;
  int realtime_priority = 0;
  int spin_us = 0;
  bool grind =
      false;  // the simulator grinds the phantom during phase 2 (grinding model in the loop)
};

int run_bench_ur5(const Ur5BenchOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::bench
