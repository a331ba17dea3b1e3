#include "lamina/core/lifecycle.hpp"

namespace lamina::core {

const char* to_string(Lifecycle state) {
  switch (state) {
    case Lifecycle::Constructed:
      return "constructed";
    case Lifecycle::Configured:
      return "configured";
    case Lifecycle::Running:
      return "running";
    case Lifecycle::Stopped:
      return "stopped";
    case Lifecycle::Fault:
      return "fault";
  }
  return "unknown";
}

bool transition_allowed(Lifecycle from, Lifecycle to) {
  if (to == Lifecycle::Fault) return true;
  switch (from) {
    case Lifecycle::Constructed:
      return to == Lifecycle::Configured || to == Lifecycle::Stopped;
    case Lifecycle::Configured:
      return to == Lifecycle::Running || to == Lifecycle::Stopped;
    case Lifecycle::Running:
      return to == Lifecycle::Stopped;
    case Lifecycle::Stopped:
      return to == Lifecycle::Stopped;
    case Lifecycle::Fault:
      return to == Lifecycle::Stopped;
  }
  return false;
}

}  // namespace lamina::core
