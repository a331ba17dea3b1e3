// Subcommands of the `lamina` executable. Each adds itself to the CLI11 app and returns the
// process exit code when run: 0 success, 1 runtime failure, 2 bad input or usage.
#pragma once

#include <signal.h>

#include <functional>

#include <CLI/CLI.hpp>

#include "lamina/core/registry.hpp"

namespace lamina::app {

// The action to run after parsing; set by the subcommand that was chosen.
using Action = std::function<int()>;

void add_run_command(CLI::App& app, Action& action, const core::ComponentRegistry& registry);
void add_components_command(CLI::App& app, Action& action, const core::ComponentRegistry& registry);
void add_topics_command(CLI::App& app, Action& action);
void add_echo_command(CLI::App& app, Action& action);
void add_record_command(CLI::App& app, Action& action);
void add_replay_command(CLI::App& app, Action& action, const core::ComponentRegistry& registry);
void add_info_command(CLI::App& app, Action& action);
void add_phantom_command(CLI::App& app, Action& action);
void add_roi_command(CLI::App& app, Action& action);
// `bench` and every benchmark under it (apps/bench).
void add_bench_command(CLI::App& app, Action& action);
void add_sample_command(CLI::App& app, Action& action);
void add_plan_command(CLI::App& app, Action& action);
void add_operator_command(CLI::App& app, Action& action);
void add_report_command(CLI::App& app, Action& action);
void add_register_command(CLI::App& app, Action& action);
void add_sim_command(CLI::App& app, Action& action);
void add_sim_ndi_command(CLI::App& app, Action& action);

// Every component type this executable can host.
void register_all_components(core::ComponentRegistry& registry);

// Domain from --domain, else $LAMINA_DOMAIN, else 0.
int resolve_domain(int cli_value);

// Blocks SIGINT and SIGTERM in the calling thread and every thread it starts later (call it
// before any DDS thread exists) and returns that set for sigwait / sigtimedwait: a stop
// request then takes the orderly shutdown path, never an async handler.
sigset_t block_stop_signals();

}  // namespace lamina::app
