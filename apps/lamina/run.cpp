// `lamina run FILE.yaml`: host the components a composition lists, all of them (lab bench) or
// a subset with --only (one process per component, or spread over PCs).
#include <pthread.h>
#include <signal.h>

#include <chrono>
#include <iostream>
#include <thread>

#include "commands.hpp"
#include "lamina/core/discovery_peers.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/core/host.hpp"
#include "lamina/core/logging.hpp"
#include "lamina/core/security.hpp"
#include "lamina/recorder/dds_recorder.hpp"
#include "lamina/recorder/recording.hpp"

namespace lamina::app {

namespace {
std::string joined_peers(const std::vector<std::string>& peers) {
  std::string out;
  for (const auto& p : peers) out += (out.empty() ? "" : ",") + p;
  return out;
}

struct RunOptions {
  std::string file;
  std::vector<std::string> only;
  std::vector<std::string> overrides;
  int domain = -1;
  double duration_s = 0;
  std::string profile;
  std::string log_level = "info";
  std::string record;  // recording file, empty: none
};

int run(const RunOptions& o, const core::ComponentRegistry& registry) {
  core::set_log_level(o.log_level);
  auto spec = core::load_composition(o.file);
  // Overrides first, against every component of the file: one command line can then start each
  // process of a split composition (`--only X` with the same --set list), and a typo still fails.
  core::apply_overrides(spec, o.overrides);
  core::select_components(spec, o.only);
  if (o.domain >= 0) {
    spec.domain_id = o.domain;
  } else if (std::getenv("LAMINA_DOMAIN")) {
    spec.domain_id = resolve_domain(-1);
  }
  if (!o.profile.empty()) spec.participant_profile = o.profile;

  // SIGINT/SIGTERM are taken by a dedicated thread (sigwait), never by an async handler, so
  // shutdown runs the normal, orderly path. Block them before any DDS thread exists.
  const sigset_t signals = block_stop_signals();

  core::HostOptions host_options;
  host_options.domain_id = spec.domain_id;
  host_options.participant_profile = spec.participant_profile;
  host_options.data_sharing = spec.data_sharing;
  host_options.participant_name =
      "lamina:" + (o.only.empty() ? std::string("all") : o.only.front());
  // One identity per process: a split run takes its component's role, a composed run "bench".
  host_options.security = core::security_from_environment("");
  if (host_options.security && host_options.security->role.empty()) {
    std::vector<std::string> types;
    for (const auto& c : spec.components) types.push_back(c.type);
    host_options.security->role = core::security_role_for(types);
  }
  host_options.discovery_peers = core::discovery_peers_from_environment();
  core::Host host(host_options);
  host.add_all(registry, spec);
  host.configure_all();

  std::thread signal_thread([&host, signals] {
    int sig = 0;
    if (sigwait(&signals, &sig) == 0) host.request_shutdown(0);
  });
  signal_thread.detach();

  std::cerr << "lamina run: " << spec.components.size() << " component(s) from " << spec.source
            << " on domain " << spec.domain_id << " (profile " << spec.participant_profile
            << (host_options.security
                    ? ", DDS Security as role '" + host_options.security->role + "'"
                    : std::string(", plain DDS"))
            << (host_options.discovery_peers.empty()
                    ? std::string()
                    : ", discovery peers " + joined_peers(host_options.discovery_peers))
            << ")\n";
  // The recorder (its own participant in this process) starts before the components, so it
  // is listening when their first samples go out.
  std::unique_ptr<recorder::DdsRecorder> flight_recorder;
  if (!o.record.empty()) {
    recorder::RecorderOptions ro;
    ro.path = o.record;
    ro.domain_id = spec.domain_id;
    ro.participant_profile = spec.participant_profile;
    ro.log = [](const std::string& line) { std::cerr << "lamina run: recorder: " << line << "\n"; };
    try {
      flight_recorder = std::make_unique<recorder::DdsRecorder>(ro);
    } catch (const recorder::RecordingError& e) {
      std::cerr << "error: --record: " << e.what() << "\n";
      return 2;
    }
    std::this_thread::sleep_for(
        std::chrono::milliseconds(300));  // discovery of the recorder by the other participant
  }
  const auto t0 = std::chrono::steady_clock::now();
  host.start_all();
  std::optional<std::chrono::nanoseconds> limit;
  if (o.duration_s > 0) limit = std::chrono::nanoseconds(static_cast<int64_t>(o.duration_s * 1e9));
  const int code = host.wait_for_shutdown(limit);
  host.stop_all();
  if (flight_recorder) {
    flight_recorder->stop();
    const auto st = flight_recorder->stats();
    std::cerr << "lamina run: recorded " << st.samples << " samples on " << st.topics
              << " topic(s) to " << o.record << "\n";
  }
  int faulted = 0;
  for (const auto& c : host.components()) {
    if (!c->fault_reason().empty()) {
      std::cerr << "lamina run: component '" << c->name() << "' failed: " << c->fault_reason()
                << "\n";
      ++faulted;
    }
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cerr << "lamina run: stopped after " << secs << " s, exit code " << (faulted ? 1 : code)
            << "\n";
  return faulted ? 1 : code;
}
}  // namespace

void add_run_command(CLI::App& app, Action& action, const core::ComponentRegistry& registry) {
  auto o = std::make_shared<RunOptions>();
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
  cmd->callback([&action, o, &registry] { action = [o, &registry] { return run(*o, registry); }; });
}

}  // namespace lamina::app
