// `lamina replay FILE`: a recording republished with its timing, or components re-run on it
// deterministically (`through`; components/recorder).
#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace lamina::verbs {

struct ReplayOptions {
  std::string file;
  std::vector<std::string> topics, exclude;  // fnmatch patterns
  int domain = -1;                           // -1: $LAMINA_DOMAIN, else 0
  std::string profile = "loopback";
  double rate = 1.0;  // speed factor; 0: as fast as possible
  double start_delay_s = 1.0;
  // Deterministic re-run of these components of `composition`, offline, on the recording's time.
  std::vector<std::string> through;
  std::string composition;
  std::vector<std::string> overrides;  // component.param=value
  std::string out;                     // what they publish, as a new recording
  double tail_s = 0;                   // their timers keep running this long after the last sample
};

int run_replay(const ReplayOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::verbs
