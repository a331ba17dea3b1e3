// `lamina bench console`: box edit -> surface drawn in headless chromium, vs bare DDS.
#pragma once

#include <array>
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace lamina::bench {

struct ConsoleBenchOptions {
  int edits = 30;
  int domain = -1;
  std::string node = "/usr/bin/node";
  std::string chromium = "/usr/bin/chromium";
  double phantom_spacing_mm = 0.3;
  bool no_antialias = false;
};

int run_bench_console(const ConsoleBenchOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::bench
