// Republishes a recording on a domain: one writer per topic with the QoS it was recorded
// with (reliable, latched, exclusive), each sample's original CDR bytes at its original
// spacing (reception times) divided by `rate`, or as fast as the transport takes them.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace lamina::recorder {

struct ReplayOptions {
  std::string path;
  int domain_id = 0;
  std::string participant_profile = "loopback";
  std::vector<std::string> topics;  // fnmatch patterns; empty: all
  std::vector<std::string>
      exclude;                 // fnmatch patterns left out (e.g. what a re-run component writes)
  double rate = 1.0;           // 0: as fast as possible
  double start_delay_s = 1.0;  // lets late readers match before the first sample
  std::function<void(const std::string&)> log;
  std::function<void(std::uint64_t done, std::uint64_t total)> progress;
};

struct ReplayStats {
  std::uint64_t samples = 0;
  std::uint64_t skipped = 0;  // undecodable bytes
  std::string warning;        // the recording was damaged (read up to its last intact sample)
};

ReplayStats replay_on_dds(const ReplayOptions& options);  // throws RecordingError, core::DdsError

}  // namespace lamina::recorder
