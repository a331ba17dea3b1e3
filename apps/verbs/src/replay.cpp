#include "lamina/verbs/replay.hpp"

#include <iomanip>
#include <map>

#include "lamina/core/composition.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/core/logging.hpp"
#include "lamina/recorder/dds_replay.hpp"
#include "lamina/recorder/decode.hpp"
#include "lamina/recorder/offline_replay.hpp"
#include "lamina/verbs/common.hpp"

namespace lamina::verbs {

namespace {

// What a re-run produced that people look at: plans and safety events.
void print_outputs(const recorder::OfflineReplayResult& r, std::ostream& out) {
  std::map<std::string, int> per_topic;
  for (const auto& x : r.outputs) ++per_topic[x.topic + " (" + x.writer + ")"];
  for (const auto& [t, n] : per_topic) out << "  " << std::setw(5) << n << "  " << t << "\n";
  for (const auto& x : r.outputs) {
    if (x.type_name == "lamina::GrindingPath") {
      if (auto j = recorder::sample_json(x.type_name, x.cdr))
        out << "plan " << (*j)["plan_hash"].get<std::string>()
            << (j->value("verified", false) ? " verified" : " NOT verified") << " (" << x.writer
            << ")\n";
    } else if (x.type_name == "lamina::SafetyEvent") {
      if (auto j = recorder::sample_json(x.type_name, x.cdr))
        out << "safety event (" << x.writer << "): " << (*j)["rule"].get<std::string>()
            << (j->value("armed", false) ? " armed" : " not armed") << ": "
            << (*j)["message"].get<std::string>() << "\n";
    }
  }
}

}  // namespace

int run_replay(const ReplayOptions& o, std::ostream& out, std::ostream& err) {
  if (!o.through.empty()) {
    if (o.composition.empty())
      throw core::Error("--through needs --composition (the file with the components' parameters)");
    auto spec = core::load_composition(o.composition);
    core::apply_overrides(spec, o.overrides);
    core::select_components(spec, o.through);
    core::set_log_level("warn");
    recorder::OfflineReplayOptions ro;
    ro.recording = o.file;
    ro.output = o.out;
    ro.tail_s = o.tail_s;
    ro.progress = [&err](std::uint64_t done, std::uint64_t total) {
      err << "lamina replay: " << done << " / " << total << " samples\r" << std::flush;
    };
    const auto r = recorder::replay_through_components(ro, all_components(), spec.components);
    err << "\n";
    if (!r.warning.empty()) err << "warning: " << r.warning << "\n";
    out << "re-ran " << o.through.size() << " component(s) on " << r.samples_in
        << " recorded samples of " << r.input_topics.size() << " topic(s); " << r.outputs.size()
        << " samples out" << (o.out.empty() ? "" : " (written to " + o.out + ")") << "\n";
    print_outputs(r, out);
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
  ro.log = [&err](const std::string& line) { err << "lamina replay: " << line << "\n"; };
  ro.progress = [&err](std::uint64_t done, std::uint64_t total) {
    err << "lamina replay: " << done << " / " << total << " samples\n";
  };
  const auto st = recorder::replay_on_dds(ro);
  if (!st.warning.empty()) err << "warning: " << st.warning << "\n";
  err << "lamina replay: " << st.samples << " samples published on domain " << ro.domain_id
      << (st.skipped ? ", " + std::to_string(st.skipped) + " undecodable skipped" : std::string())
      << "\n";
  return 0;
}

}  // namespace lamina::verbs
