// `lamina components [--ports [--json]]`: the CLI binding of verbs::run_components.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "lamina/verbs/components.hpp"

namespace lamina::app {

void add_components_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<verbs::ComponentsOptions>();
  auto* cmd = app.add_subcommand("components", "List the component types this executable can host");
  cmd->add_flag("--ports", o->ports,
                "each type's ports (direction, topic, type, QoS profile; every parameter at its "
                "default) and parameters, from the code");
  cmd->add_flag("--json", o->json, "with --ports: one JSON document");
  cmd->callback(
      [&action, o] { action = [o] { return verbs::run_components(*o, std::cout, std::cerr); }; });
}

}  // namespace lamina::app
