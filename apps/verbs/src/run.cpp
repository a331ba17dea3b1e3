#include "lamina/verbs/run.hpp"

#include <pthread.h>
#include <signal.h>

#include <chrono>
#include <thread>

#include "lamina/core/discovery_peers.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/core/host.hpp"
#include "lamina/core/logging.hpp"
#include "lamina/core/security.hpp"
#include "lamina/recorder/dds_recorder.hpp"
#include "lamina/recorder/recording.hpp"
#include "lamina/verbs/common.hpp"

namespace lamina::verbs {

namespace {
std::string joined_peers(const std::vector<std::string>& peers) {
  std::string out;
  for (const auto& p : peers) out += (out.empty() ? "" : ",") + p;
  return out;
}

}  // namespace

int run_run(const RunOptions& o, std::ostream& /*out*/, std::ostream& err) {
  const core::ComponentRegistry& registry = all_components();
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

  err << "lamina run: " << spec.components.size() << " component(s) from " << spec.source
      << " on domain " << spec.domain_id << " (profile " << spec.participant_profile
      << (host_options.security ? ", DDS Security as role '" + host_options.security->role + "'"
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
    ro.log = [&err](const std::string& line) { err << "lamina run: recorder: " << line << "\n"; };
    try {
      flight_recorder = std::make_unique<recorder::DdsRecorder>(ro);
    } catch (const recorder::RecordingError& e) {
      throw recorder::RecordingError(std::string("--record: ") + e.what());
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
    err << "lamina run: recorded " << st.samples << " samples on " << st.topics << " topic(s) to "
        << o.record << " (" << st.dropped << " dropped)\n";
  }
  int faulted = 0;
  for (const auto& c : host.components()) {
    if (!c->fault_reason().empty()) {
      err << "lamina run: component '" << c->name() << "' failed: " << c->fault_reason() << "\n";
      ++faulted;
    }
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  err << "lamina run: stopped after " << secs << " s, exit code " << (faulted ? 1 : code) << "\n";
  return faulted ? 1 : code;
}

}  // namespace lamina::verbs
