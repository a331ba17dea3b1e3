// The clocks Lamina stamps with. CLOCK_MONOTONIC is shared by every process on a host, so
// benchmarks and simulators compare stamps taken in different processes; CLOCK_REALTIME goes
// into sample headers (stamp_ns) because it means the same thing on every PC.
#pragma once

#include <time.h>

#include <cstdint>

namespace lamina::core {

inline std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

inline std::int64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

}  // namespace lamina::core
