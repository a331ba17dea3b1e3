// `lamina replay FILE`: a recording republished with its timing, or components re-run on it
// deterministically (--through; components/recorder).
#include <pthread.h>
#include <signal.h>
#include <time.h>

#include <iomanip>
#include <iostream>
#include <map>

#include "commands.hpp"
#include "lamina/core/composition.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/core/logging.hpp"
#include "lamina/recorder/dds_recorder.hpp"
#include "lamina/recorder/dds_replay.hpp"
#include "lamina/recorder/decode.hpp"
#include "lamina/recorder/offline_replay.hpp"
#include "lamina/recorder/recording.hpp"

namespace lamina::app {

namespace {

struct ReplayCliOptions {
  std::string file;
  std::vector<std::string> topics, exclude;
  int domain = -1;
  std::string profile = "loopback";
  double rate = 1.0;
  double start_delay_s = 1.0;
  // Deterministic re-run
  std::vector<std::string> through;
  std::string composition;
  std::vector<std::string> overrides;
  std::string out;
  double tail_s = 0;
};

// What a re-run produced that people look at: plans and safety events.
void print_outputs(const recorder::OfflineReplayResult& r) {
  std::map<std::string, int> per_topic;
  for (const auto& x : r.outputs) ++per_topic[x.topic + " (" + x.writer + ")"];
  for (const auto& [t, n] : per_topic) std::cout << "  " << std::setw(5) << n << "  " << t << "\n";
  for (const auto& x : r.outputs) {
    if (x.type_name == "lamina::GrindingPath") {
      if (auto j = recorder::sample_json(x.type_name, x.cdr))
        std::cout << "plan " << (*j)["plan_hash"].get<std::string>()
                  << (j->value("verified", false) ? " verified" : " NOT verified") << " ("
                  << x.writer << ")\n";
    } else if (x.type_name == "lamina::SafetyEvent") {
      if (auto j = recorder::sample_json(x.type_name, x.cdr))
        std::cout << "safety event (" << x.writer << "): " << (*j)["rule"].get<std::string>()
                  << (j->value("armed", false) ? " armed" : " not armed") << ": "
                  << (*j)["message"].get<std::string>() << "\n";
    }
  }
}

int replay(const ReplayCliOptions& o, const core::ComponentRegistry& registry) {
  try {
    if (!o.through.empty()) {
      if (o.composition.empty()) {
        std::cerr
            << "error: --through needs --composition (the file with the components' parameters)\n";
        return 2;
      }
      auto spec = core::load_composition(o.composition);
      core::apply_overrides(spec, o.overrides);
      core::select_components(spec, o.through);
      core::set_log_level("warn");
      recorder::OfflineReplayOptions ro;
      ro.recording = o.file;
      ro.output = o.out;
      ro.tail_s = o.tail_s;
      ro.progress = [](std::uint64_t done, std::uint64_t total) {
        std::cerr << "lamina replay: " << done << " / " << total << " samples\r" << std::flush;
      };
      const auto r = recorder::replay_through_components(ro, registry, spec.components);
      std::cerr << "\n";
      if (!r.warning.empty()) std::cerr << "warning: " << r.warning << "\n";
      std::cout << "re-ran " << o.through.size() << " component(s) on " << r.samples_in
                << " recorded samples of " << r.input_topics.size() << " topic(s); "
                << r.outputs.size() << " samples out"
                << (o.out.empty() ? "" : " (written to " + o.out + ")") << "\n";
      print_outputs(r);
      return 0;
    }
    recorder::ReplayOptions ro;
    ro.path = o.file;
    ro.domain_id = resolve_domain(o.domain);
    ro.participant_profile = o.profile;
    ro.topics = o.topics;
    ro.exclude = o.exclude;
    ro.rate = o.rate;
    ro.start_delay_s = o.start_delay_s;
    ro.log = [](const std::string& line) { std::cerr << "lamina replay: " << line << "\n"; };
    ro.progress = [](std::uint64_t done, std::uint64_t total) {
      std::cerr << "lamina replay: " << done << " / " << total << " samples\n";
    };
    const auto st = recorder::replay_on_dds(ro);
    if (!st.warning.empty()) std::cerr << "warning: " << st.warning << "\n";
    std::cerr << "lamina replay: " << st.samples << " samples published on domain " << ro.domain_id
              << (st.skipped ? ", " + std::to_string(st.skipped) + " undecodable skipped"
                             : std::string())
              << "\n";
    return 0;
  } catch (const recorder::RecordingError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const core::CompositionError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const core::ParameterError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace

void add_replay_command(CLI::App& app, Action& action, const core::ComponentRegistry& registry) {
  auto po = std::make_shared<ReplayCliOptions>();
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
      [&action, po, &registry] { action = [po, &registry] { return replay(*po, registry); }; });
}

}  // namespace lamina::app
