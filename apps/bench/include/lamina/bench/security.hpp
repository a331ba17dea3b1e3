// `lamina bench security`: RobotState latency and throughput, plain vs DDS Security.
#pragma once

#include <array>
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace lamina::bench {

struct SecurityBenchOptions {
  int domain = -1;
  int samples = 5000;
  double rate_hz = 500;
  double throughput_s = 3;
  int rounds = 2;
};

int run_bench_security(const SecurityBenchOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::bench
