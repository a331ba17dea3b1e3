// A deterministic re-run of components against a recording, without DDS and on the
// recording's time: the components (e.g. planner and safety monitor, constructed from a
// composition with their parameters) get the recorded samples of the topics they read, in
// arrival order, at their recorded arrival times; their timers fire on that virtual time;
// what they write goes to each other (as over DDS) and into an output recording. The same
// recording gives the same output bytes on every run.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "lamina/core/composition.hpp"
#include "lamina/core/registry.hpp"

namespace lamina::recorder {

struct OfflineReplayOptions {
  std::string recording;
  std::string output;  // output recording (must not exist); empty: not written
  // After the last recorded sample, keep the timers running this long (virtual time).
  double tail_s = 0.0;
  std::function<void(std::uint64_t done, std::uint64_t total)> progress;
};

struct OfflineOutput {
  std::string topic;
  std::string type_name;
  std::string writer;  // component name
  std::int64_t time_monotonic_ns = 0;
  std::vector<std::uint8_t> cdr;
};

struct OfflineReplayResult {
  std::vector<OfflineOutput> outputs;  // in the order written
  std::uint64_t samples_in = 0;
  std::vector<std::string> input_topics;
  std::string warning;  // damaged recording: read up to its last intact sample
};

// Component types that may be re-run: they touch no device. Others are refused (they would
// open sockets and serial ports on a replay).
bool replayable_type(const std::string& type);

// Throws RecordingError (bad recording), CompositionError / ParameterError (bad components).
OfflineReplayResult replay_through_components(const OfflineReplayOptions& options,
                                              const core::ComponentRegistry& registry,
                                              const std::vector<core::ComponentSpec>& components);

}  // namespace lamina::recorder
