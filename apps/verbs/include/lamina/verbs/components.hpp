// `lamina components [--ports [--json]]`: the component types this executable can host, and with
// `ports` each type's ports (direction, topic, type, QoS profile) and parameters as the code
// declares them, so docs/TOPICS.md and the component READMEs can be checked against the code.
#pragma once

#include <ostream>

namespace lamina::verbs {

struct ComponentsOptions {
  bool ports = false;
  bool json = false;  // with ports: one JSON document
};

int run_components(const ComponentsOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::verbs
