#include "lamina/verbs/record.hpp"

#include <pthread.h>
#include <signal.h>
#include <time.h>

#include <chrono>
#include <iomanip>
#include <memory>

#include "lamina/recorder/dds_recorder.hpp"
#include "lamina/recorder/recording.hpp"
#include "lamina/verbs/common.hpp"

namespace lamina::verbs {

int run_record(const RecordOptions& o, std::ostream& /*out*/, std::ostream& err) {
  const sigset_t signals = block_stop_signals();
  recorder::RecorderOptions ro;
  ro.path = o.out;
  ro.domain_id = resolve_domain(o.domain);
  ro.participant_profile = o.profile;
  ro.topics = o.topics;
  ro.commit_period_ms = o.commit_ms;
  ro.log = [&err](const std::string& line) { err << "lamina record: " << line << "\n"; };
  auto rec = std::make_unique<recorder::DdsRecorder>(ro);  // RecordingError: a bad file
  err << "lamina record: recording domain " << ro.domain_id << " (profile " << o.profile << ") to "
      << o.out << (o.duration_s > 0 ? "" : "; Ctrl-C to stop") << "\n";
  const auto t0 = std::chrono::steady_clock::now();
  while (true) {
    timespec wait{1, 0};
    const int sig = sigtimedwait(&signals, nullptr, &wait);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto st = rec->stats();
    err << "lamina record: " << std::fixed << std::setprecision(0) << secs << " s, " << st.samples
        << " samples, " << st.topics << " topics, " << std::setprecision(1)
        << static_cast<double>(st.bytes) / (1024.0 * 1024.0) << " MiB\n";
    if (sig > 0 || (o.duration_s > 0 && secs >= o.duration_s)) break;
  }
  rec->stop();
  const auto st = rec->stats();
  err << "lamina record: " << st.samples << " samples on " << st.topics << " topic(s) in " << o.out
      << (st.dropped ? ", " + std::to_string(st.dropped) + " not stored" : std::string()) << "\n";
  return st.dropped ? 1 : 0;
}

}  // namespace lamina::verbs
