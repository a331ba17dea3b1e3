// `lamina replay FILE`: the CLI binding of verbs::run_replay.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "lamina/verbs/replay.hpp"

namespace lamina::app {

void add_replay_command(CLI::App& app, Action& action) {
  auto po = std::make_shared<verbs::ReplayOptions>();
  auto* rep = app.add_subcommand("replay",
                                 "Republish a recording with its timing, or re-run components on "
                                 "it deterministically (--through)");
  rep->add_option("file", po->file, "the recording")->required();
  rep->add_option("--rate", po->rate, "speed factor (2: twice as fast; 0: as fast as possible)")
      ->check(CLI::Range(0.0, 1000.0));
  rep->add_option("--topics", po->topics, "only these topics (fnmatch patterns)");
  rep->add_option("--exclude", po->exclude,
                  "leave these topics out (fnmatch), e.g. what a live re-run component writes");
  rep->add_option("--domain", po->domain, "DDS domain (default $LAMINA_DOMAIN, else 0)")
      ->check(CLI::Range(0, 232));
  rep->add_option("--profile", po->profile, "participant profile (loopback, lan)");
  rep->add_option("--start-delay", po->start_delay_s,
                  "seconds for readers to match before the first sample")
      ->check(CLI::Range(0.0, 60.0));
  rep->add_option(
      "--through", po->through,
      "re-run these components of --composition on the recording, offline, on its time");
  rep->add_option("--composition", po->composition,
                  "with --through: the composition file with their parameters")
      ->check(CLI::ExistingFile);
  rep->add_option("--set", po->overrides,
                  "with --through: override a parameter (component.param=value)");
  rep->add_option("--out", po->out,
                  "with --through: write what they publish to this new recording");
  rep->add_option("--tail", po->tail_s,
                  "with --through: keep their timers running this long after the last sample")
      ->check(CLI::Range(0.0, 3600.0));
  rep->callback(
      [&action, po] { action = [po] { return verbs::run_replay(*po, std::cout, std::cerr); }; });
}

}  // namespace lamina::app
