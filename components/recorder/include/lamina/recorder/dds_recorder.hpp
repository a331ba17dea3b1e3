// Records every Lamina topic seen on a domain (or those matching `topics`) into a recording:
// its own participant learns the writers from discovery, makes a reader per topic matching
// the writer's QoS (reliable, latched, exclusive as offered), and a writer thread stores the
// samples, committing every `commit_period_ms`. Runs inside another process (lamina run
// --record) or as `lamina record`.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace lamina::recorder {

struct RecorderOptions {
  std::string path;  // the recording file (must not exist)
  int domain_id = 0;
  std::string participant_profile = "loopback";
  std::vector<std::string> topics;  // fnmatch patterns; empty: every Lamina topic
  int commit_period_ms = 100;
  std::function<void(const std::string&)> log;  // one line per event (new topic, errors)
};

struct RecorderStats {
  std::uint64_t samples = 0;
  std::uint64_t bytes = 0;
  std::uint64_t topics = 0;
  std::uint64_t dropped = 0;  // samples that could not be serialized or stored
};

class DdsRecorder {
 public:
  explicit DdsRecorder(RecorderOptions options);  // throws RecordingError / core::DdsError
  ~DdsRecorder();                                 // stops, commits
  DdsRecorder(const DdsRecorder&) = delete;
  DdsRecorder& operator=(const DdsRecorder&) = delete;
  void stop();
  RecorderStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lamina::recorder
