// `lamina bench NAME`: the CLI verb; the benchmarks themselves live in apps/bench/.
#include "bench.hpp"

namespace lamina::app {

void add_bench_command(CLI::App& app, Action& action) {
  auto* bench = app.add_subcommand("bench", "Benchmarks that print what they measured");
  bench->require_subcommand(1);
  add_volume_transfer_bench(*bench, action);
  add_ur5_bench(*bench, action);
  add_ndi_bench(*bench, action);
  add_stop_latency_bench(*bench, action);
  add_grinding_sweep_bench(*bench, action);
  add_recorder_bench(*bench, action);
  add_security_bench(*bench, action);
  add_console_bench(*bench, action);
}

}  // namespace lamina::app
