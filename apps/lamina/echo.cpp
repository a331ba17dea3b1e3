// `lamina echo`: the CLI binding of verbs::run_echo.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "lamina/verbs/echo.hpp"

namespace lamina::app {

void add_echo_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<verbs::EchoOptions>();
  auto* cmd = app.add_subcommand("echo", "Print samples of a Lamina topic as JSON lines");
  cmd->add_option("topic", o->topic, "topic name, e.g. lamina/robot/state")->required();
  cmd->add_option("--domain", o->domain, "DDS domain id (default $LAMINA_DOMAIN, else 0)")
      ->check(CLI::Range(0, 232));
  cmd->add_option("--count", o->count, "stop after this many samples (0: until the timeout)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--timeout", o->timeout_s, "seconds to wait in all")
      ->check(CLI::Range(0.1, 86400.0));
  cmd->add_flag("--meta", o->meta, "wrap each sample with topic, type and source timestamp");
  cmd->add_option(
      "--type", o->type,
      "the topic's type (e.g. lamina::RobotState): read at once, without discovering the writer "
      "first (needed with a discovery server)");
  cmd->add_option("--qos", o->qos,
                  "with --type: the reader's QoS intent (telemetry, latched, command, safety, "
                  "bulk, heartbeat)");
  cmd->add_option("--profile", o->profile, "participant profile");
  cmd->callback(
      [&action, o] { action = [o] { return verbs::run_echo(*o, std::cout, std::cerr); }; });
}

}  // namespace lamina::app
