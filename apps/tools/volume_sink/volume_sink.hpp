// volume_sink: receives a volume over DDS like any imaging component would, verifies it
// against the announced checksum, optionally saves it to a file, and writes a JSON summary.
// Used to check a deployment ("does the volume reach that PC intact?") and by benchmarks.
//
// Ports (prefix = `topic_prefix`, default "lamina/volume"):
//   <prefix>/info    lamina::VolumeInfo   latched
//   <prefix>/chunks  lamina::VolumeChunk  bulk
// Parameters: save (file path, optional), summary (JSON path), timeout_s (60),
//             exit_when_done (true)
#pragma once

#include "lamina/core/registry.hpp"

namespace lamina::tools {

void register_volume_sink(core::ComponentRegistry& registry);

}  // namespace lamina::tools
