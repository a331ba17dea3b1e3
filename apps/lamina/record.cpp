// `lamina record OUT`: every Lamina topic of the domain into one recording (components/recorder).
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

struct RecordOptions {
  std::string out;
  std::vector<std::string> topics;
  int domain = -1;
  std::string profile = "loopback";
  double duration_s = 0;
  int commit_ms = 100;
};

int record(const RecordOptions& o) {
  const sigset_t signals = block_stop_signals();
  recorder::RecorderOptions ro;
  ro.path = o.out;
  ro.domain_id = resolve_domain(o.domain);
  ro.participant_profile = o.profile;
  ro.topics = o.topics;
  ro.commit_period_ms = o.commit_ms;
  ro.log = [](const std::string& line) { std::cerr << "lamina record: " << line << "\n"; };
  std::unique_ptr<recorder::DdsRecorder> rec;
  try {
    rec = std::make_unique<recorder::DdsRecorder>(ro);
  } catch (const recorder::RecordingError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  std::cerr << "lamina record: recording domain " << ro.domain_id << " (profile " << o.profile
            << ") to " << o.out << (o.duration_s > 0 ? "" : "; Ctrl-C to stop") << "\n";
  const auto t0 = std::chrono::steady_clock::now();
  while (true) {
    timespec wait{1, 0};
    const int sig = sigtimedwait(&signals, nullptr, &wait);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto st = rec->stats();
    std::cerr << "lamina record: " << std::fixed << std::setprecision(0) << secs << " s, "
              << st.samples << " samples, " << st.topics << " topics, " << std::setprecision(1)
              << static_cast<double>(st.bytes) / (1024.0 * 1024.0) << " MiB\n";
    if (sig > 0 || (o.duration_s > 0 && secs >= o.duration_s)) break;
  }
  rec->stop();
  const auto st = rec->stats();
  std::cerr << "lamina record: " << st.samples << " samples on " << st.topics << " topic(s) in "
            << o.out
            << (st.dropped ? ", " + std::to_string(st.dropped) + " not stored" : std::string())
            << "\n";
  return st.dropped ? 1 : 0;
}

}  // namespace

void add_record_command(CLI::App& app, Action& action) {
  auto ro = std::make_shared<RecordOptions>();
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
  rec->callback([&action, ro] { action = [ro] { return record(*ro); }; });
}

}  // namespace lamina::app
