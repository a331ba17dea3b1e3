// The planner component: turns the sampler's surface pairs, the registration, the bit's tool
// calibration and the volume into a verified grinding path and its URScript motion program.
//
// Ports:
//   in  `pairs_topic`        (lamina/sampler/pairs)                 lamina::SurfacePairs latched
//   per box edit in  `registration_topic` (lamina/registration/result) lamina::Registration latched
//   on registration in  `calibration_topic`  (lamina/registration/tool_calibration)
//   lamina::ToolCalibration  latched  on calibration (tool `tool_id`) in  `volume_prefix`/info,
//   /chunks (lamina/volume)               VolumeInfo / VolumeChunk latched / bulk, once per volume
//   out `path_topic`         (lamina/planner/path)                  lamina::GrindingPath latched
//   per plan out `program_topic`      (lamina/robot/program)                 lamina::MotionProgram
//   command  per verified plan
//
// A plan is made whenever an input changes and all of them are there (pairs of the loaded
// volume, a registration, the tool calibration unless `tcp_offset_mm` is given). A verified plan
// is published with its hash on both topics; a refused plan is published as a GrindingPath with
// verified = false and no MotionProgram, and the first violation is logged, so the console
// shows it and the safety monitor and the adapter see that nothing may run.
//
// Parameters: margin_mm (1), layer_mm (0.5), burr_radius_mm (1.5), c_m (0.5), v_min_mm_s (10),
//   v_max_mm_s (25), velocity (image|constant), constant_speed_mm_s (17.5), force_radius_mm
//   (2.5), force_threshold (0.5), force_profile (linear|uniform|gaussian), scallop_mm (0.1),
//   blend_max_mm (0.5), retract_mm (3), max_registration_age_s (1800), tool_id (bit),
//   tcp_offset_mm ("x,y,z", instead of a calibration), acceleration_m_s2 (0.5), and the topics.
#pragma once

#include "lamina/core/registry.hpp"

namespace lamina::planner {

void register_components(core::ComponentRegistry& registry);

}  // namespace lamina::planner
