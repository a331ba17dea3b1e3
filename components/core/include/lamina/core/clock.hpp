// The clocks Lamina stamps with. CLOCK_MONOTONIC is shared by every process on a host, so
// benchmarks and simulators compare stamps taken in different processes; CLOCK_REALTIME goes
// into sample headers (stamp_ns) because it means the same thing on every PC.
//
// A deterministic replay (components/recorder) runs components on a recording's time: it
// installs a VirtualClock, and then every stamp and every "now" in the process is the
// recording's. Only a replay does this; a running system never does.
#pragma once

#include <time.h>

#include <atomic>
#include <cstdint>

namespace lamina::core {

struct VirtualClock {
  std::atomic<std::int64_t> monotonic_ns{0};
  std::atomic<std::int64_t> realtime_ns{0};
};

namespace detail {
extern std::atomic<const VirtualClock*> g_virtual_clock;
}

// nullptr: back to the system's clocks.
inline void install_virtual_clock(const VirtualClock* clock) {
  detail::g_virtual_clock.store(clock);
}
inline bool virtual_clock_installed() {
  return detail::g_virtual_clock.load(std::memory_order_relaxed) != nullptr;
}

inline std::int64_t monotonic_ns() {
  if (const VirtualClock* v = detail::g_virtual_clock.load(std::memory_order_relaxed))
    return v->monotonic_ns.load();
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

inline std::int64_t realtime_ns() {
  if (const VirtualClock* v = detail::g_virtual_clock.load(std::memory_order_relaxed))
    return v->realtime_ns.load();
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

}  // namespace lamina::core
