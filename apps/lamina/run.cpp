// `lamina run FILE.yaml`: the CLI binding of verbs::run_run.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "lamina/verbs/run.hpp"

namespace lamina::app {

void add_run_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<verbs::RunOptions>();
  auto* cmd = app.add_subcommand("run", "Host the components of a composition file");
  cmd->add_option("file", o->file, "composition file (apps/compositions/*.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--only", o->only, "host only these components (by name)");
  cmd->add_option("--set", o->overrides, "override a parameter: component.param=value");
  cmd->add_option("--domain", o->domain, "DDS domain id (default: file, then $LAMINA_DOMAIN)")
      ->check(CLI::Range(0, 232));
  cmd->add_option("--duration", o->duration_s,
                  "stop after this many seconds (0: until SIGINT/SIGTERM)");
  cmd->add_option("--profile", o->profile, "participant profile (loopback, lan)");
  cmd->add_option("--log-level", o->log_level, "trace, debug, info, warn, error");
  cmd->add_option(
      "--record", o->record,
      "record every Lamina topic of the domain into this file (a new SQLite recording)");
  cmd->callback(
      [&action, o] { action = [o] { return verbs::run_run(*o, std::cout, std::cerr); }; });
}

}  // namespace lamina::app
