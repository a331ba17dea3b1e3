#include "realtime.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <time.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "lamina/core/clock.hpp"

namespace lamina::sim::ur5 {

bool set_realtime_priority(int priority) {
  sched_param sp{};
  sp.sched_priority = priority;
  return pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
}

bool lock_process_memory(std::string* why) {
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) return true;
  if (why) *why = std::strerror(errno);
  return false;
}

void set_timer_slack_ns(unsigned long slack_ns) { ::prctl(PR_SET_TIMERSLACK, slack_ns, 0, 0, 0); }

void prefault_stack(std::size_t bytes) {
  // A VLA would be non-standard; a fixed upper bound keeps the frame size known.
  constexpr std::size_t kMax = 256 * 1024;
  unsigned char buffer[kMax];
  volatile unsigned char* page = buffer;  // volatile stores: the compiler cannot drop the touches
  const std::size_t n = bytes < kMax ? bytes : kMax;
  for (std::size_t i = 0; i < n; i += 4096) page[i] = 0;
}

void sleep_until_ns(std::int64_t deadline_ns, std::int64_t spin_ns) {
  const std::int64_t wake_ns = deadline_ns - (spin_ns > 0 ? spin_ns : 0);
  timespec t{};
  t.tv_sec = static_cast<time_t>(wake_ns / 1000000000);
  t.tv_nsec = static_cast<long>(wake_ns % 1000000000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {}
  if (spin_ns <= 0) return;
  while (core::monotonic_ns() < deadline_ns) {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();  // eases the sibling hyperthread and the memory bus while spinning
#endif
  }
}

PiMutex::PiMutex() {
  pthread_mutexattr_t a;
  pthread_mutexattr_init(&a);
  // Without PTHREAD_PRIO_INHERIT the mutex still works, only without the boost.
  pthread_mutexattr_setprotocol(&a, PTHREAD_PRIO_INHERIT);
  if (pthread_mutex_init(&m_, &a) != 0) {
    pthread_mutexattr_destroy(&a);
    throw std::runtime_error("PiMutex: pthread_mutex_init failed");
  }
  pthread_mutexattr_destroy(&a);
}
PiMutex::~PiMutex() { pthread_mutex_destroy(&m_); }
void PiMutex::lock() { pthread_mutex_lock(&m_); }
bool PiMutex::try_lock() { return pthread_mutex_trylock(&m_) == 0; }
void PiMutex::unlock() { pthread_mutex_unlock(&m_); }

}  // namespace lamina::sim::ur5
