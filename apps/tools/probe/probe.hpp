// Probe components: a source that publishes a deterministic stream and a latched sample, and a
// sink that checks every value against the same formula. They prove that DDS works between
// components however they are deployed (one process, one process each, several PCs): a lab
// engineer runs `lamina run apps/compositions/probe.yaml` on the new network before anything else.
//
// Ports (topic prefix is the `topic_prefix` parameter, default "lamina/probe"):
//   out <prefix>/samples  lamina::RobotState    latched, history = count  rate_hz (200 Hz)
//   out <prefix>/latched  lamina::Registration  latched                   once at start
#pragma once

#include <cstdint>
#include <string>

#include "lamina/core/registry.hpp"
#include "robot.h"
#include "registration.h"

namespace lamina::probe {

// The i-th sample (i >= 1) of the probe stream; every field depends on i.
lamina::RobotState expected_state(uint64_t i);
// The latched sample the source publishes.
lamina::Registration expected_latched();
// Order-sensitive digest of the first `count` samples' contents, as the sink computes it.
uint64_t expected_digest(uint64_t count);
// Digest step: folds one sample into a running digest.
uint64_t fold_digest(uint64_t digest, const lamina::RobotState& s);

void register_components(core::ComponentRegistry& registry);

}  // namespace lamina::probe
