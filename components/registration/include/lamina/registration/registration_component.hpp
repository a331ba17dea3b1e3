// The registration component: finds the registration block's six balls in the volume, and from
// the tracker's view of the block marker M_R relative to the base marker M_B computes the
// image-to-tracker registration T_NI; chained with the tracker-to-robot registration T_RN it
// publishes T_RI (Eq. 9) with FRE and the predicted TRE at the target.
//
// Ports (topic parameter, default topic):
//   in  `volume_prefix`/info (lamina/volume/info)       lamina::VolumeInfo    latched
//       once per volume
//   in  `volume_prefix`/chunks (lamina/volume/chunks)   lamina::VolumeChunk   bulk
//       once per volume
//   in  `tool_pose_topic` (lamina/tracker/tool_pose)    lamina::ToolPose      telemetry
//       deadline 150 ms, 20-60 Hz per tool
//   out `fiducials_topic` (lamina/registration/fiducials)  lamina::FiducialSet  latched
//       on detection (frame I)
//   out `result_topic` (lamina/registration/result)     lamina::Registration  latched
//       on registration
//
// Parameters (table with defaults and ranges: README.md):
//   volume_prefix, tool_pose_topic, fiducials_topic, result_topic: the topics above
//   base_tool (M_B), block_tool (M_R): tool ids of the markers
//   average_frames (20): valid tracker frames averaged (ball positions in N) before registering
//   fle_mm (0.25): fiducial localisation error for the predicted TRE (Polaris Vicra)
//   target_image_mm [x, y, z]: where the TRE is predicted (default: the volume's centre)
//   T_robot_tracker: 4x4 rows (from `lamina register paired`), with fre_tracker_robot_mm (0);
//                    absent: the Registration carries T_NI only and valid stays false
//   max_marker_rms_mm (0.5): tracker frames whose markers fit worse than this are not used
// The registration is computed once per volume, when enough tracker frames have arrived;
// a new volume restarts it.
#pragma once

#include "lamina/core/registry.hpp"

namespace lamina::registration {

void register_components(core::ComponentRegistry& registry);

}  // namespace lamina::registration
