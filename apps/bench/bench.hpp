// `lamina bench ...`: the benchmarks, each of which prints what it measured (docs/BENCHMARKS.md
// gives each figure with its command). Each adds its subcommand under `bench`
// (apps/lamina/bench.cpp makes that one and calls them all). Support shared by every benchmark:
// core::percentile (the one percentile), core::self_executable with core::ChildProcess (the
// runs in other processes), raw_endpoint.hpp (the one raw Fast DDS baseline endpoint) and
// core::make_params (parameter sets in code).
#pragma once

#include <CLI/CLI.hpp>

#include "commands.hpp"

namespace lamina::app {

// volume between two processes: component vs raw Fast DDS
void add_volume_transfer_bench(CLI::App& bench, Action& action);
// UR5 simulator tick jitter and the adapter's receive -> decode -> publish latency
void add_ur5_bench(CLI::App& bench, Action& action);
// NDI simulator -> adapter -> ToolPose on DDS
void add_ndi_bench(CLI::App& bench, Action& action);
// offending RobotState -> safety_monitor -> stopl at the UR5 simulator, beside a raw round trip
void add_stop_latency_bench(CLI::App& bench, Action& action);
// constant speed vs C_m 0.1..0.9 on the simulator's grinding model
void add_grinding_sweep_bench(CLI::App& bench, Action& action);
// the flight recorder's CPU, bytes and loss after kill -9
void add_recorder_bench(CLI::App& bench, Action& action);
// RobotState latency and throughput, plain vs DDS Security
void add_security_bench(CLI::App& bench, Action& action);
// box edit -> surface drawn in headless chromium, vs bare DDS
void add_console_bench(CLI::App& bench, Action& action);

}  // namespace lamina::app
