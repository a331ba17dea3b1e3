// The ndi_adapter component: tracks the configured tools with an NDI optical tracker (serial
// Polaris Vicra/Spectra or TCP Vega) and publishes their poses.
//
// Ports (both outputs; prefix = `topic_prefix`, default "lamina/tracker"):
//   <prefix>/tool_pose  lamina::ToolPose (key tool_id)  telemetry, deadline 3 tracker periods
//                       one sample per tool per new tracker frame (20 Hz Vicra, 60 Hz Spectra)
//   <prefix>/frame      lamina::TrackerFrame            telemetry, deadline 3 tracker periods
//                       every tool of one frame
// ToolPose: status VALID / MISSING / DISABLED / OUT_OF_VOLUME / PARTIALLY_OUT_OF_VOLUME;
// pose_camera (tracker camera frame, header.frame_id "tracker") is filled whenever the
// device returned a transform (VALID, and with reply option 0800 the out-of-volume states),
// zero otherwise; pose_base is the pose in the base marker's frame N (relative_valid only
// when both the tool and the base marker are VALID). When the link is lost every tool is
// published once as MISSING, so no reader keeps a stale pose; the adapter reconnects.
//
// Parameters (table: README.md):
//   topic_prefix  prefix of both topics             (default "lamina/tracker")
//   rate_hz       tracker frame rate, 1 to 500 Hz   (default 20; sets the deadline and polling)
//   transport     serial | tcp                      (default serial)
//   device        serial device path                (required for serial)
//   baud          COMM rate after INIT              (serial; default 115200)
//   host, port    Vega address                      (tcp; default 127.0.0.1:8765)
//   mode          bx | tx                           (default bx)
//   reply_option  4 hex digits, with 0001           (default "0801")
//   base_tool_id  the base marker                   (default "M_B")
//   tools         [{tool_id: M_B, rom: builtin:M_B}, {tool_id: M_P, rom: /path/probe.rom}, ...]
//                 (required; rom defaults to builtin:<tool_id>)
#pragma once

#include "lamina/core/registry.hpp"

namespace lamina::ndi {

void register_components(core::ComponentRegistry& registry);

}  // namespace lamina::ndi
