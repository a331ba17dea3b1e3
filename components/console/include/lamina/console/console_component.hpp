// The console component: the surgeon's console in a browser. It serves the page (HTTP +
// WebSocket, lamina/console/web_server.hpp, bound to 127.0.0.1 by default) and bridges it to
// the DDS topics: the browser's box edits, stop, re-arm and execute become samples; surfaces,
// sampled points, the plan, the registration, the robot, the tracker and every safety event
// go to the browser (JSON text, binary frames for meshes, points, the path and slices). It
// runs wherever it is started, like any component: on the robot's PC or another one.
//
// Ports (fixed topic names; table with rates: README.md):
//   out lamina/roi/box              lamina::BoundingBox      command    per box edit
//   out lamina/safety/stop          lamina::StopCommand      safety     per STOP press
//                                                                       (channel "operator")
//   out lamina/operator/command     lamina::OperatorCommand  command    per re-arm / execute
//   in  lamina/roi/box              lamina::BoundingBox      command    other consoles / tools
//   in  lamina/roi/mesh             lamina::SurfaceMesh      latched    per box edit
//   in  lamina/sampler/pairs        lamina::SurfacePairs     latched    per box edit
//   in  lamina/planner/path         lamina::GrindingPath     latched    per plan
//   in  lamina/registration/result  lamina::Registration     latched    per registration
//   in  lamina/volume/info          lamina::VolumeInfo       latched    once per volume, if slices
//   in  lamina/volume/chunks        lamina::VolumeChunk      bulk       once per volume, if slices
//   in  lamina/robot/state          lamina::RobotState       telemetry  125/500 Hz (deadline
//                                                                       relaxed), sent on at
//                                                                       telemetry_hz
//   in  lamina/robot/motion_status  lamina::MotionStatus     latched    per change
//   in  lamina/tracker/tool_pose    lamina::ToolPose         telemetry  20-60 Hz (deadline
//                                                                       relaxed), sent on at
//                                                                       telemetry_hz
//   in  lamina/safety/stop          lamina::StopCommand      safety     per stop
//   in  lamina/safety/event         lamina::SafetyEvent      safety     per event
//   in  lamina/safety/status        lamina::SafetyStatus     heartbeat  per monitor, ~1 Hz
//   in  lamina/system/heartbeat     lamina::Heartbeat        heartbeat  per component, ~1 Hz
//
// Parameters (details: README.md):
//   slices        subscribe to the volume for the slices (default true; read at construction)
//   bind          address to listen on (default 127.0.0.1; another address is an explicit choice)
//   port          TCP port, 0 to 65535 (default 0: a free one; the URL is printed either way)
//   web_root      the page's folder (default: components/console/web of the source tree)
//   box_file      a box.json shown (not sent) until the first edit; default none
//   url_file      the URL is also written to this file on start (scripts, tests); default none
//   telemetry_hz  robot and tracker updates to the browser, 0.5 to 500 Hz (default 20)
//   operator_id   written into operator commands, 1 to 63 characters (default "console")
#pragma once

#include "lamina/core/registry.hpp"

namespace lamina::console {

void register_components(core::ComponentRegistry& registry);

}  // namespace lamina::console
