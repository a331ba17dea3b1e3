// `lamina topics`: the CLI binding of verbs::run_topics.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "lamina/verbs/topics.hpp"

namespace lamina::app {

void add_topics_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<verbs::TopicsOptions>();
  auto* cmd = app.add_subcommand(
      "topics", "List the topics seen on the domain (name, type, writers, readers)");
  cmd->add_option("--domain", o->domain, "DDS domain id (default $LAMINA_DOMAIN, else 0)")
      ->check(CLI::Range(0, 232));
  cmd->add_option("--wait", o->wait_s, "seconds to listen for discovery")
      ->check(CLI::Range(0.1, 600.0));
  cmd->add_flag("--json", o->json, "print JSON");
  cmd->add_option("--profile", o->profile, "participant profile");
  cmd->callback(
      [&action, o] { action = [o] { return verbs::run_topics(*o, std::cout, std::cerr); }; });
}

}  // namespace lamina::app
