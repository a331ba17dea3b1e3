// `lamina bench recorder`: the flight recorder's CPU, bytes and loss after kill -9.
#pragma once

#include <array>
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace lamina::bench {

struct RecorderBenchOptions {
  double duration_s = 20;
  int trials = 20;
  int domain = -1;
};

int run_bench_recorder(const RecorderBenchOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::bench
