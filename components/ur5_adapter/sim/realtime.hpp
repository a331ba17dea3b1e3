// Real-time helpers for the simulator's controller loop: SCHED_FIFO, locked memory, a
// priority-inheriting mutex, absolute-deadline sleeping with an optional final spin. Each helper
// reports whether the system allowed it, so that the caller can say so at start instead of
// silently running with normal scheduling.
#pragma once

#include <pthread.h>

#include <cstdint>
#include <string>

namespace lamina::sim::ur5 {

// SCHED_FIFO for the calling thread; false (and nothing changed) when not permitted.
bool set_realtime_priority(int priority);

// mlockall(MCL_CURRENT | MCL_FUTURE): no page faults on the tick path once memory is touched.
// False (with errno's text in `why`) when not permitted (needs CAP_IPC_LOCK or RLIMIT_MEMLOCK).
bool lock_process_memory(std::string* why);

// Timer slack of the calling thread (Linux adds 50 us by default to every SCHED_OTHER sleep;
// SCHED_FIFO threads get none).
void set_timer_slack_ns(unsigned long slack_ns);

// Touches `bytes` of the calling thread's stack so that the tick never faults it in later.
void prefault_stack(std::size_t bytes);

// Sleeps until CLOCK_MONOTONIC reaches deadline_ns (absolute: no drift from the time spent
// between deadlines), then, when spin_ns > 0, wakes spin_ns early and busy-waits the rest, which
// trades a little CPU for the sleep's wake-up latency.
void sleep_until_ns(std::int64_t deadline_ns, std::int64_t spin_ns);

// A mutex with priority inheritance: when the SCHED_FIFO tick thread waits for it, whoever holds
// it (the I/O thread, an API caller at normal priority) runs at the tick's priority until it
// unlocks, so that a preempted low-priority holder cannot delay a tick indefinitely. Satisfies
// Lockable (std::lock_guard, std::unique_lock).
class PiMutex {
 public:
  PiMutex();
  ~PiMutex();
  PiMutex(const PiMutex&) = delete;
  PiMutex& operator=(const PiMutex&) = delete;
  void lock();
  bool try_lock();
  void unlock();

 private:
  pthread_mutex_t m_;
};

}  // namespace lamina::sim::ur5
