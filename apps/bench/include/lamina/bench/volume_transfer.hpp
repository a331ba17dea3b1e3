// `lamina bench volume-transfer`: volume between two processes: component vs raw Fast DDS.
#pragma once

#include <array>
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace lamina::bench {

struct VolumeTransferBenchOptions {
  std::string role = "orchestrate";
  int domain = -1;
  int runs = 3;
  std::array<uint32_t, 3> dims = {512, 512, 256};
  double chunk_mib = 2.0;
  std::string out;
  std::string self;
};

int run_bench_volume_transfer(const VolumeTransferBenchOptions& options, std::ostream& out,
                              std::ostream& err);

}  // namespace lamina::bench
