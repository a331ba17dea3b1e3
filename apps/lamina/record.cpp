// `lamina record`: the CLI binding of verbs::run_record.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "lamina/verbs/record.hpp"

namespace lamina::app {

void add_record_command(CLI::App& app, Action& action) {
  auto ro = std::make_shared<verbs::RecordOptions>();
  auto* rec = app.add_subcommand(
      "record", "Record every Lamina topic of the domain into one file (SQLite), until Ctrl-C");
  rec->add_option("out", ro->out, "the new recording file")->required();
  rec->add_option("--topics", ro->topics,
                  "only these topics (fnmatch patterns, e.g. 'lamina/robot/*')");
  rec->add_option("--domain", ro->domain, "DDS domain (default $LAMINA_DOMAIN, else 0)")
      ->check(CLI::Range(0, 232));
  rec->add_option("--profile", ro->profile, "participant profile (loopback, lan)");
  rec->add_option("--duration", ro->duration_s,
                  "stop after this many seconds (0: until SIGINT/SIGTERM)");
  rec->add_option("--commit-ms", ro->commit_ms,
                  "commit period: at most this much is lost on a kill -9")
      ->check(CLI::Range(1, 10000));
  rec->callback(
      [&action, ro] { action = [ro] { return verbs::run_record(*ro, std::cout, std::cerr); }; });
}

}  // namespace lamina::app
