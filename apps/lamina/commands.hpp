// The `lamina` executable's verbs as CLI11 bindings: each file adds its subcommand, fills the
// verb's Options (apps/verbs, lamina::verbs) and sets the action that runs it. The exit code is
// the verb's; main maps every error a verb throws to 2 (bad input) or 1 (runtime failure).
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace lamina::app {

// The action to run after parsing; set by the subcommand that was chosen.
using Action = std::function<int()>;

void add_run_command(CLI::App& app, Action& action);
void add_components_command(CLI::App& app, Action& action);
void add_topics_command(CLI::App& app, Action& action);
void add_echo_command(CLI::App& app, Action& action);
void add_record_command(CLI::App& app, Action& action);
void add_replay_command(CLI::App& app, Action& action);
void add_info_command(CLI::App& app, Action& action);
void add_phantom_command(CLI::App& app, Action& action);
void add_roi_command(CLI::App& app, Action& action);
void add_sample_command(CLI::App& app, Action& action);
void add_plan_command(CLI::App& app, Action& action);
void add_operator_command(CLI::App& app, Action& action);
void add_report_command(CLI::App& app, Action& action);
void add_register_command(CLI::App& app, Action& action);
// `sim ur5` and `sim ndi`.
void add_sim_command(CLI::App& app, Action& action);
// `bench` and every benchmark under it (apps/bench).
void add_bench_command(CLI::App& app, Action& action);

}  // namespace lamina::app
