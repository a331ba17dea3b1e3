// The console component: the surgeon's console in a browser. It serves the page (HTTP +
// WebSocket, lamina/console/web_server.hpp, bound to 127.0.0.1 by default) and bridges it to
// the DDS topics: the browser's box edits, stop, re-arm and execute become samples; surfaces,
// sampled points, the plan, the registration, the robot, the tracker and every safety event
// go to the browser (JSON text, binary frames for meshes, points, the path and slices). It
// runs wherever it is started, like any component: on the robot's PC or another one.
//
// Ports:
//   out  lamina/roi/box              lamina::BoundingBox     command    per box edit in the browser
//   out  lamina/safety/stop          lamina::StopCommand     safety     per stop press (channel
//   "operator") out  lamina/operator/command     lamina::OperatorCommand command    per re-arm /
//   execute press in   lamina/roi/box              lamina::BoundingBox     command    boxes of
//   other consoles / tools in   lamina/roi/mesh             lamina::SurfaceMesh     latched    per
//   box edit in   lamina/sampler/pairs        lamina::SurfacePairs    latched    per box edit in
//   lamina/planner/path         lamina::GrindingPath    latched    per plan in
//   lamina/registration/result  lamina::Registration    latched    per registration in
//   lamina/volume/info, /chunks lamina::VolumeInfo/Chunk latched/bulk once per volume (slices;
//                                                            param slices=false leaves them out)
//   in   lamina/robot/state          lamina::RobotState      telemetry  125/500 Hz, sent on at
//   telemetry_hz in   lamina/robot/motion_status  lamina::MotionStatus    latched    per change in
//   lamina/tracker/tool_pose    lamina::ToolPose        telemetry  20-60 Hz, sent on at
//   telemetry_hz in   lamina/safety/stop          lamina::StopCommand     safety     per stop in
//   lamina/safety/event         lamina::SafetyEvent     safety     per event in
//   lamina/safety/status        lamina::SafetyStatus    heartbeat  per monitor, ~1 Hz and on change
//   in   lamina/system/heartbeat     lamina::Heartbeat       heartbeat  per component, ~1 Hz
//
// Parameters:
//   bind          address to listen on (default 127.0.0.1; another address is an explicit choice)
//   port          TCP port (default 0: a free one; the URL is printed either way)
//   web_root      the page's folder (default: components/console/web of the source tree)
//   box_file      a box.json shown (not sent) until the first edit; default none
//   url_file      the URL is also written to this file on start (scripts, tests); default none
//   slices        subscribe to the volume for the slices (default true)
//   telemetry_hz  robot and tracker updates to the browser (default 20)
//   operator_id   written into operator commands (default "console")
#pragma once

#include "lamina/core/registry.hpp"

namespace lamina::console {

void register_components(core::ComponentRegistry& registry);

}  // namespace lamina::console
