#include "lamina/ur5/rt/rt_packet.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "lamina/core/errors.hpp"

namespace lamina::ur5::rt {

std::uint32_t read_be_u32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

void write_be_u32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}

double read_be_double(const std::uint8_t* p) {
  std::uint64_t bits = 0;
  for (int i = 0; i < 8; ++i) bits = (bits << 8) | p[i];
  double v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

void write_be_double(std::uint8_t* p, double v) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  for (int i = 7; i >= 0; --i) {
    p[i] = static_cast<std::uint8_t>(bits);
    bits >>= 8;
  }
}

const char* robot_mode_name(int mode) {
  switch (mode) {
    case -1:
      return "NO_CONTROLLER";
    case 0:
      return "DISCONNECTED";
    case 1:
      return "CONFIRM_SAFETY";
    case 2:
      return "BOOTING";
    case 3:
      return "POWER_OFF";
    case 4:
      return "POWER_ON";
    case 5:
      return "IDLE";
    case 6:
      return "BACKDRIVE";
    case 7:
      return "RUNNING";
    case 8:
      return "UPDATING_FIRMWARE";
    default:
      return "UNKNOWN";
  }
}

const char* safety_mode_name(int mode) {
  switch (mode) {
    case 1:
      return "NORMAL";
    case 2:
      return "REDUCED";
    case 3:
      return "PROTECTIVE_STOP";
    case 4:
      return "RECOVERY";
    case 5:
      return "SAFEGUARD_STOP";
    case 6:
      return "SYSTEM_EMERGENCY_STOP";
    case 7:
      return "ROBOT_EMERGENCY_STOP";
    case 8:
      return "VIOLATION";
    case 9:
      return "FAULT";
    case 10:
      return "VALIDATE_JOINT_ID";
    case 11:
      return "UNDEFINED_SAFETY_MODE";
    case 12:
      return "AUTOMATIC_MODE_SAFEGUARD_STOP";
    case 13:
      return "SYSTEM_THREE_POSITION_ENABLING_STOP";
    default:
      return "UNKNOWN";
  }
}

std::string ControllerVersion::to_string() const {
  return std::to_string(major) + "." + std::to_string(minor);
}

ControllerVersion parse_version(const std::string& text) {
  ControllerVersion v;
  std::size_t dot = text.find('.');
  try {
    if (dot == std::string::npos || dot == 0 || dot + 1 >= text.size())
      throw core::InvalidArgument("");
    std::size_t used = 0;
    v.major = std::stoi(text.substr(0, dot), &used);
    if (used != dot) throw core::InvalidArgument("");
    // "3.15.7" is fine: only major.minor select the layout.
    const std::string rest = text.substr(dot + 1);
    v.minor = std::stoi(rest, &used);
    if (used != rest.size() && rest[used] != '.') throw core::InvalidArgument("");
  } catch (const std::exception&) {
    throw core::InvalidArgument("controller version '" + text +
                                "' is not <major>.<minor> (e.g. 3.15 or 5.11)");
  }
  if (v.major != 3 && v.major != 5) {
    throw core::InvalidArgument("controller version '" + text +
                                "': only CB3 (3.x) and e-Series (5.x) are supported");
  }
  if (v.minor < 0)
    throw core::InvalidArgument("controller version '" + text + "': negative minor version");
  return v;
}

std::size_t packet_size_for(const ControllerVersion& v) {
  if (v.major == 3) {
    if (v.minor <= 1) return 1044;
    if (v.minor <= 4) return 1060;
    if (v.minor <= 9) return 1108;
    if (v.minor <= 13) return 1116;
    return 1140;
  }
  if (v.minor <= 3) return 1108;
  if (v.minor <= 8) return 1116;
  if (v.minor == 9) return 1140;
  return 1220;
}

const char* to_string(DecodeError error) {
  switch (error) {
    case DecodeError::kNone:
      return "ok";
    case DecodeError::kTooShort:
      return "message too short";
    case DecodeError::kSizeMismatch:
      return "message size field does not match the message length";
    case DecodeError::kUnsupportedSize:
      return "unsupported message size (pre-3.0 layout or garbage)";
    case DecodeError::kNotFinite:
      return "non-finite value in a state field";
    case DecodeError::kBadEnum:
      return "mode field is not a valid integer code";
  }
  return "?";
}

namespace {

template <std::size_t N>
void read_array(const std::uint8_t* base, std::size_t off, std::array<double, N>& out) {
  for (std::size_t i = 0; i < N; ++i) out[i] = read_be_double(base + off + 8 * i);
}
template <std::size_t N>
void write_array(std::uint8_t* base, std::size_t off, const std::array<double, N>& in) {
  for (std::size_t i = 0; i < N; ++i) write_be_double(base + off + 8 * i, in[i]);
}

// An integer code carried in a double must be exactly an integer in [lo, hi].
bool read_code(const std::uint8_t* base, std::size_t off, int lo, int hi, int& out) {
  const double v = read_be_double(base + off);
  if (!std::isfinite(v) || v != std::floor(v) || v < lo || v > hi) return false;
  out = static_cast<int>(v);
  return true;
}

template <std::size_t N>
bool all_finite(const std::array<double, N>& a) {
  for (double v : a) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

}  // namespace

DecodeError decode(const std::uint8_t* data, std::size_t size, RtState& out) {
  if (size < 4) return DecodeError::kTooShort;
  const std::size_t declared = read_be_u32(data);
  if (declared < kMinCb3Size || declared > kMaxPlausibleSize) return DecodeError::kUnsupportedSize;
  if (size < declared) return DecodeError::kTooShort;
  if (size != declared) return DecodeError::kSizeMismatch;
  out.message_size = declared;
  out.time_s = read_be_double(data + offset::kTime);
  read_array(data, offset::kQTarget, out.q_target_rad);
  read_array(data, offset::kQdTarget, out.qd_target_rad_s);
  read_array(data, offset::kQActual, out.q_actual_rad);
  read_array(data, offset::kQdActual, out.qd_actual_rad_s);
  read_array(data, offset::kIActual, out.i_actual_a);
  read_array(data, offset::kToolVectorActual, out.tcp_pose_actual);
  read_array(data, offset::kTcpSpeedActual, out.tcp_speed_actual);
  read_array(data, offset::kTcpForce, out.tcp_force);
  read_array(data, offset::kToolVectorTarget, out.tcp_pose_target);
  read_array(data, offset::kTcpSpeedTarget, out.tcp_speed_target);
  out.digital_input_bits = read_be_double(data + offset::kDigitalInputBits);
  read_array(data, offset::kMotorTemperatures, out.motor_temperatures_c);
  out.controller_timer_s = read_be_double(data + offset::kControllerTimer);
  read_array(data, offset::kToolAccelerometer, out.tool_accelerometer);
  out.speed_scaling = read_be_double(data + offset::kSpeedScaling);
  out.linear_momentum_norm = read_be_double(data + offset::kLinearMomentumNorm);
  out.v_main = read_be_double(data + offset::kVMain);
  out.v_robot = read_be_double(data + offset::kVRobot);
  out.i_robot = read_be_double(data + offset::kIRobot);
  read_array(data, offset::kVActual, out.v_actual);

  // Corruption checks on what a client acts on: time, poses, speeds, force and the modes.
  if (!std::isfinite(out.time_s) || out.time_s < 0) return DecodeError::kNotFinite;
  if (!all_finite(out.q_actual_rad) || !all_finite(out.qd_actual_rad_s) ||
      !all_finite(out.tcp_pose_actual) || !all_finite(out.tcp_speed_actual) ||
      !all_finite(out.tcp_force)) {
    return DecodeError::kNotFinite;
  }
  if (!read_code(data, offset::kRobotMode, -1, 255, out.robot_mode)) return DecodeError::kBadEnum;
  if (!read_code(data, offset::kSafetyMode, 0, 255, out.safety_mode)) return DecodeError::kBadEnum;
  for (std::size_t j = 0; j < 6; ++j) {
    if (!read_code(data, offset::kJointModes + 8 * j, 0, 255, out.joint_modes[j]))
      return DecodeError::kBadEnum;
  }

  out.has_program_state = declared >= 1060;
  if (out.has_program_state) {
    out.digital_outputs = read_be_double(data + offset::kDigitalOutputs);
    if (!read_code(data, offset::kProgramState, 0, 255, out.program_state))
      return DecodeError::kBadEnum;
  }
  out.has_elbow = declared >= 1108;
  if (out.has_elbow) {
    read_array(data, offset::kElbowPosition, out.elbow_position_m);
    read_array(data, offset::kElbowVelocity, out.elbow_velocity_m_s);
  }
  out.has_safety_status = declared >= 1116;
  if (out.has_safety_status && !read_code(data, offset::kSafetyStatus, 0, 255, out.safety_status)) {
    return DecodeError::kBadEnum;
  }
  out.has_payload = declared >= 1220;
  if (out.has_payload) {
    out.payload_mass_kg = read_be_double(data + offset::kPayloadMass);
    read_array(data, offset::kPayloadCog, out.payload_cog_m);
    read_array(data, offset::kPayloadInertia, out.payload_inertia);
  }
  return DecodeError::kNone;
}

void encode(const RtState& s, std::size_t size, std::vector<std::uint8_t>& out) {
  bool known = false;
  for (std::size_t k : kKnownSizes) known = known || k == size;
  if (!known)
    throw core::InvalidArgument("rt::encode: " + std::to_string(size) +
                                " is not a known packet size");
  out.assign(size, 0);
  std::uint8_t* d = out.data();
  write_be_u32(d, static_cast<std::uint32_t>(size));
  write_be_double(d + offset::kTime, s.time_s);
  write_array(d, offset::kQTarget, s.q_target_rad);
  write_array(d, offset::kQdTarget, s.qd_target_rad_s);
  write_array(d, offset::kQActual, s.q_actual_rad);
  write_array(d, offset::kQdActual, s.qd_actual_rad_s);
  write_array(d, offset::kIActual, s.i_actual_a);
  write_array(d, offset::kToolVectorActual, s.tcp_pose_actual);
  write_array(d, offset::kTcpSpeedActual, s.tcp_speed_actual);
  write_array(d, offset::kTcpForce, s.tcp_force);
  write_array(d, offset::kToolVectorTarget, s.tcp_pose_target);
  write_array(d, offset::kTcpSpeedTarget, s.tcp_speed_target);
  write_be_double(d + offset::kDigitalInputBits, s.digital_input_bits);
  write_array(d, offset::kMotorTemperatures, s.motor_temperatures_c);
  write_be_double(d + offset::kControllerTimer, s.controller_timer_s);
  write_be_double(d + offset::kRobotMode, s.robot_mode);
  for (std::size_t j = 0; j < 6; ++j)
    write_be_double(d + offset::kJointModes + 8 * j, s.joint_modes[j]);
  write_be_double(d + offset::kSafetyMode, s.safety_mode);
  write_array(d, offset::kToolAccelerometer, s.tool_accelerometer);
  write_be_double(d + offset::kSpeedScaling, s.speed_scaling);
  write_be_double(d + offset::kLinearMomentumNorm, s.linear_momentum_norm);
  write_be_double(d + offset::kVMain, s.v_main);
  write_be_double(d + offset::kVRobot, s.v_robot);
  write_be_double(d + offset::kIRobot, s.i_robot);
  write_array(d, offset::kVActual, s.v_actual);
  if (size >= 1060) {
    write_be_double(d + offset::kDigitalOutputs, s.digital_outputs);
    write_be_double(d + offset::kProgramState, s.program_state);
  }
  if (size >= 1108) {
    write_array(d, offset::kElbowPosition, s.elbow_position_m);
    write_array(d, offset::kElbowVelocity, s.elbow_velocity_m_s);
  }
  if (size >= 1116) write_be_double(d + offset::kSafetyStatus, s.safety_status);
  if (size >= 1220) {
    write_be_double(d + offset::kPayloadMass, s.payload_mass_kg);
    write_array(d, offset::kPayloadCog, s.payload_cog_m);
    write_array(d, offset::kPayloadInertia, s.payload_inertia);
  }
}

}  // namespace lamina::ur5::rt
