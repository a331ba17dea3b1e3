// The planner component: turns the sampler's surface pairs, the registration, the bit's tool
// calibration and the volume into a verified grinding path and its URScript motion program.
//
// Ports (default topic, the parameter that renames it):
//   in  lamina/sampler/pairs                  (pairs_topic)         lamina::SurfacePairs
//       latched, per box edit
//   in  lamina/registration/result            (registration_topic)  lamina::Registration
//       latched, on registration
//   in  lamina/registration/tool_calibration  (calibration_topic)   lamina::ToolCalibration
//       latched, on calibration (only the tool `tool_id`)
//   in  lamina/volume/info                    (volume_prefix)       lamina::VolumeInfo
//       latched, once per volume
//   in  lamina/volume/chunks                  (volume_prefix)       lamina::VolumeChunk
//       bulk, once per volume
//   out lamina/planner/path                   (path_topic)          lamina::GrindingPath
//       latched, per plan (verified or refused)
//   out lamina/robot/program                  (program_topic)       lamina::MotionProgram
//       command, per verified plan (sent again to a newly matched reader)
//
// A plan is made whenever an input changes and all of them are there (pairs of the loaded
// volume, a registration, the tool calibration unless `tcp_offset_mm` is given). A verified plan
// is published with its hash on both topics; a refused plan is published as a GrindingPath with
// verified = false and no MotionProgram, and the first violation is logged, so the console
// shows it and the safety monitor and the adapter see that nothing may run.
//
// Parameters (defaults, units and ranges: README.md): the topics above (pairs_topic,
//   registration_topic, calibration_topic, volume_prefix, path_topic, program_topic),
//   margin_mm (1), layer_mm (0.5), burr_radius_mm (1.5), blend_max_mm (0.5), retract_mm (3),
//   c_m (0.5), v_min_mm_s (10), v_max_mm_s (25), velocity (image|constant),
//   constant_speed_mm_s (17.5), force_radius_mm (2.5), force_threshold (0.5), force_profile
//   (linear|uniform|gaussian), scallop_mm (0.1), max_registration_age_s (1800),
//   acceleration_m_s2 (0.5), tool_id (bit), tcp_offset_mm ("x,y,z", instead of a calibration).
#pragma once

#include "lamina/core/registry.hpp"

namespace lamina::planner {

void register_components(core::ComponentRegistry& registry);

}  // namespace lamina::planner
