// `lamina record OUT`: every Lamina topic of the domain into one recording (components/recorder),
// until SIGINT/SIGTERM or the duration, with a progress line every second.
#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace lamina::verbs {

struct RecordOptions {
  std::string out;                  // the new recording file
  std::vector<std::string> topics;  // fnmatch patterns; empty: every Lamina topic
  int domain = -1;                  // -1: $LAMINA_DOMAIN, else 0
  std::string profile = "loopback";
  double duration_s = 0;  // 0: until SIGINT/SIGTERM
  int commit_ms = 100;    // commit period: at most this much is lost on a kill -9
};

// 0 every sample stored; 1 some not stored; a file that cannot be made throws core::Error.
int run_record(const RecordOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::verbs
