// `lamina sim ur5|ndi`: the device simulators speaking the real protocols, on loopback only.
#include "sim.hpp"

namespace lamina::app {

void add_sim_command(CLI::App& app, Action& action) {
  auto* sim =
      app.add_subcommand("sim", "Device simulators speaking the real protocols (127.0.0.1 only)");
  sim->require_subcommand(1);
  add_sim_ur5_command(*sim, action);
  add_sim_ndi_command(*sim, action);
}

}  // namespace lamina::app
