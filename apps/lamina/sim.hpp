// `lamina sim ...`: the device simulators, one subcommand each under `sim` (sim.cpp makes it).
#pragma once

#include "commands.hpp"

namespace lamina::app {

void add_sim_ur5_command(CLI::App& sim, Action& action);
void add_sim_ndi_command(CLI::App& sim, Action& action);

}  // namespace lamina::app
