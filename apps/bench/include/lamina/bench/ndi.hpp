// `lamina bench ndi`: NDI simulator -> adapter -> ToolPose on DDS.
#pragma once

#include <array>
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace lamina::bench {

struct NdiBenchOptions {
  double duration_s = 20;
  double rate_hz = 60;
  bool tcp = false;
  std::string mode = "bx";
  int domain = -1;
};

int run_bench_ndi(const NdiBenchOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::bench
