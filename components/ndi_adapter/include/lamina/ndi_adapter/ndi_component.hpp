// The ndi_adapter component: tracks the configured tools with an NDI optical tracker (serial
// Polaris Vicra/Spectra or TCP Vega) and publishes their poses.
//
// Ports (prefix = `topic_prefix`, default "lamina/tracker"):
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
// Parameters:
//   transport     serial | tcp                      (default serial)
//   device        serial device path                (serial)
//   host, port    Vega address                      (tcp; default 127.0.0.1:8765)
//   baud          COMM rate after INIT              (default 115200)
//   mode          bx | tx                           (default bx)
//   reply_option  4 hex digits                      (default "0801")
//   rate_hz       the tracker's frame rate          (default 20; sets the deadline and polling)
//   tools         [{tool_id: M_B, rom: builtin:M_B}, {tool_id: M_P, rom: /path/probe.rom}, ...]
//   base_tool_id  the base marker                   (default "M_B")
//   topic_prefix  (default "lamina/tracker")
#pragma once

#include "lamina/core/registry.hpp"

namespace lamina::ndi {

void register_components(core::ComponentRegistry& registry);

}  // namespace lamina::ndi
