// The lifecycle every component follows: construct (declare ports) -> configure (validate
// parameters) -> start -> stop. Kept apart from DDS so its rules are unit-tested alone.
#pragma once

#include <string>

namespace lamina::core {

enum class Lifecycle { Constructed, Configured, Running, Stopped, Fault };

const char* to_string(Lifecycle state);

// Legal transitions: Constructed->Configured, Configured->Running, Running->Stopped,
// Configured->Stopped, Stopped->Stopped (stop is idempotent), any->Fault.
bool transition_allowed(Lifecycle from, Lifecycle to);

}  // namespace lamina::core
