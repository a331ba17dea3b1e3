// Real-time scheduling for the threads that carry robot state and stops: SCHED_FIFO at the
// given priority for the calling thread, when the system permits it (root or CAP_SYS_NICE, an
// rtprio limit). Not permitted is not an error: the caller says so in its log and runs at
// normal priority.
#pragma once

#include <pthread.h>
#include <sched.h>

#include <cstring>
#include <string>

namespace lamina::core {

// Empty on success, else why not (strerror text).
inline std::string try_realtime_priority(int priority) {
  if (priority <= 0) return "not requested";
  sched_param sp{};
  sp.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  return rc == 0 ? std::string() : std::string(std::strerror(rc));
}

}  // namespace lamina::core
