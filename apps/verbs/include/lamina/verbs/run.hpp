// `lamina run FILE.yaml`: host the components a composition lists, all of them (lab bench) or
// a subset with `only` (one process per component, or spread over PCs), until SIGINT/SIGTERM
// or the duration.
#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace lamina::verbs {

struct RunOptions {
  std::string file;                    // composition file (apps/compositions/*.yaml)
  std::vector<std::string> only;       // host only these components (by name); empty: all
  std::vector<std::string> overrides;  // component.param=value
  int domain = -1;                     // -1: the file's, then $LAMINA_DOMAIN
  double duration_s = 0;               // 0: until SIGINT/SIGTERM
  std::string profile;                 // participant profile; empty: the file's
  std::string log_level = "info";
  std::string record;  // record the whole domain into this new file; empty: no recording
};

// 0 stopped cleanly (or the code a component asked the host to exit with); 1 a component
// faulted. Bad compositions, overrides and recording files throw core::Error.
int run_run(const RunOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::verbs
