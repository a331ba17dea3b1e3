// `lamina bench soak`: one bench (composed, recorder on) kept up for `minutes`, grinding the same
// verified plan again and again with the bone restored between runs; prints every run, the
// resident memory and CPU of every process over time, the false stops and what the recorder
// could not store.
#pragma once

#include <ostream>
#include <string>

namespace lamina::bench {

struct SoakBenchOptions {
  double minutes = 30;
  int busy_loops = 0;
  double box_half_mm = 3.0;
  std::string ur_interface = "rtde";
  // Resident memory may grow by at most this much per process from the end of the first run to
  // the end (MiB); more is reported as growth and fails the bench.
  double rss_growth_limit_mib = 20;
  std::string out;
};

int run_bench_soak(const SoakBenchOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::bench
