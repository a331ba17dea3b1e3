// `lamina bench false-stops`: K whole grinding runs at the thresholds the bench ships (bench.yaml
// as it is, the tracker's 0.25 mm noise), optionally beside busy loops, and how many of them a
// monitor stopped although nothing was wrong (with the rule that fired).
#pragma once

#include <ostream>
#include <string>

namespace lamina::bench {

struct FalseStopsBenchOptions {
  int runs = 20;
  int busy_loops = 2;        // threads spinning at normal priority beside the runs
  double box_half_mm = 3.0;  // the box's half size across (x and y of the box): ~15 s runs
  bool split = false;        // one process per component (default: composed, as the demo)
  std::string ur_interface = "rtde";
  std::string out;  // folder of the runs' logs (default: a temporary folder)
};

int run_bench_false_stops(const FalseStopsBenchOptions& options, std::ostream& out,
                          std::ostream& err);

}  // namespace lamina::bench
