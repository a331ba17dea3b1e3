// What the verbs share: the component types this executable hosts, the DDS domain a tool joins
// and the stop signals of a long-running verb.
#pragma once

#include <signal.h>

#include "lamina/core/registry.hpp"

namespace lamina::verbs {

// Every component type the `lamina` executable can host (run, components, replay --through).
const core::ComponentRegistry& all_components();
void register_all_components(core::ComponentRegistry& registry);

// Domain from the command line (>= 0), else $LAMINA_DOMAIN, else 0.
int resolve_domain(int cli_value);

// Blocks SIGINT and SIGTERM in the calling thread and every thread it starts later (call it
// before any DDS thread exists) and returns that set for sigwait / sigtimedwait: a stop
// request then takes the orderly shutdown path, never an async handler.
sigset_t block_stop_signals();

}  // namespace lamina::verbs
