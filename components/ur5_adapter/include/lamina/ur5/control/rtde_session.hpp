// The adapter's side of one RTDE session (port 30004), without threads or DDS: the handshake
// UR's own clients use (protocol 2, falling back to 1; the URControl version; the output recipe
// at the controller's rate; the speed-slider input recipe; START), and the conversion of one
// output package into the adapter's controller state (rt::RtState, the type the real-time
// interface decodes into, so that everything after it is the same for both interfaces).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "lamina/ur5/comm/tcp.hpp"
#include "lamina/ur5/rt/rt_packet.hpp"
#include "lamina/ur5/rtde/rtde.hpp"

namespace lamina::ur5::control {

struct RtdeSessionInfo {
  std::uint16_t protocol = 0;
  rtde::UrcontrolVersion version;
  double frequency_hz = 0;  // what the outputs come at
  rtde::Recipe outputs;
  rtde::Recipe inputs;  // speed_slider_mask, speed_slider_fraction
};

// The output fields asked of a controller of this version, in order: timestamp,
// actual_TCP_pose, actual_TCP_speed, actual_TCP_force, actual_q, actual_qd, robot_mode,
// safety_mode, runtime_state, speed_scaling, target_speed_fraction, and safety_status where
// the controller has it (5.4+, 3.10+).
std::vector<std::string> rtde_state_fields(const rtde::UrcontrolVersion& version);
const std::vector<std::string>& rtde_slider_fields();

// The controller's highest output rate: 125 Hz before 5.0 (CB3), 500 Hz from 5.0 (e-Series).
double rtde_max_frequency_hz(const rtde::UrcontrolVersion& version);

// The handshake on a connected socket. frequency_hz 0: the controller's maximum. Each step
// waits at most `timeout` for its reply. Throws rtde::RtdeError naming the step and what the
// controller answered (a refused protocol, NOT_FOUND or IN_USE fields, a refused START), and
// comm::TcpError when the socket fails or a reply does not come. Text messages the controller
// sends meanwhile are appended to `texts`.
RtdeSessionInfo negotiate_rtde(comm::TcpConnection& conn, rtde::PackageReader& reader,
                               double frequency_hz, std::chrono::milliseconds timeout,
                               std::vector<rtde::TextMessage>& texts);

// The input package that sets the speed slider to `fraction` ([0, 1]; throws RtdeError outside).
std::vector<std::uint8_t> speed_slider_package(const RtdeSessionInfo& session, double fraction);

// One output package's values into `out` (the fields the recipe does not carry keep their
// value). False with `why` when a value cannot be real: not finite, or a mode out of range
// (corruption; the caller counts it as a bad package).
bool rtde_to_state(const rtde::Recipe& outputs, const std::vector<rtde::Value>& values,
                   rt::RtState& out, std::string& why);

}  // namespace lamina::ur5::control
