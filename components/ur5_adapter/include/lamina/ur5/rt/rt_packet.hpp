// The UR real-time interface (port 30003) packet: a big-endian int32 message size (counting
// itself) followed only by big-endian IEEE-754 doubles, whose length depends on the controller
// software version (docs/reference/ur-protocol.md §2.2-2.3). No DDS, no sockets: decode and
// encode work on byte buffers and are unit-tested alone.
//
// Sizes by version: 1044 (3.0-3.1), 1060 (3.2-3.4), 1108 (3.5-3.9, 5.0-5.3),
// 1116 (3.10-3.13, 5.4-5.8), 1140 (3.14-3.15, 5.9), 1220 (5.10+). The decoder accepts any
// size >= 1044 (CB3 layout prefix) and ignores bytes it does not know, so newer controllers do
// not break it; sizes below 1044 (CB2, 1.x) use another layout and are refused.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace lamina::ur5::rt {

// Byte offsets from the first byte of the message (the size field is at 0).
namespace offset {
constexpr std::size_t kMessageSize = 0;
constexpr std::size_t kTime = 4;
constexpr std::size_t kQTarget = 12;
constexpr std::size_t kQdTarget = 60;
constexpr std::size_t kQddTarget = 108;
constexpr std::size_t kITarget = 156;
constexpr std::size_t kMTarget = 204;
constexpr std::size_t kQActual = 252;
constexpr std::size_t kQdActual = 300;
constexpr std::size_t kIActual = 348;
constexpr std::size_t kIControl = 396;
constexpr std::size_t kToolVectorActual = 444;
constexpr std::size_t kTcpSpeedActual = 492;
constexpr std::size_t kTcpForce = 540;
constexpr std::size_t kToolVectorTarget = 588;
constexpr std::size_t kTcpSpeedTarget = 636;
constexpr std::size_t kDigitalInputBits = 684;
constexpr std::size_t kMotorTemperatures = 692;
constexpr std::size_t kControllerTimer = 740;
constexpr std::size_t kTestValue = 748;
constexpr std::size_t kRobotMode = 756;
constexpr std::size_t kJointModes = 764;
constexpr std::size_t kSafetyMode = 812;
constexpr std::size_t kToolAccelerometer = 868;
constexpr std::size_t kSpeedScaling = 940;
constexpr std::size_t kLinearMomentumNorm = 948;
constexpr std::size_t kVMain = 972;
constexpr std::size_t kVRobot = 980;
constexpr std::size_t kIRobot = 988;
constexpr std::size_t kVActual = 996;
constexpr std::size_t kDigitalOutputs = 1044;  // 3.2+
constexpr std::size_t kProgramState = 1052;    // 3.2+
constexpr std::size_t kElbowPosition = 1060;   // 3.5 / 5.0+
constexpr std::size_t kElbowVelocity = 1084;   // 3.5 / 5.0+
constexpr std::size_t kSafetyStatus = 1108;    // 3.10 / 5.4+
constexpr std::size_t kPayloadMass = 1140;     // 5.10+
constexpr std::size_t kPayloadCog = 1148;      // 5.10+
constexpr std::size_t kPayloadInertia = 1172;  // 5.10+
}  // namespace offset

constexpr std::size_t kMinCb3Size = 1044;        // smallest CB3 3.x layout
constexpr std::size_t kMaxPlausibleSize = 4096;  // anything longer is treated as garbage
constexpr std::array<std::size_t, 6> kKnownSizes = {1044, 1060, 1108, 1116, 1140, 1220};

// Robot and safety modes carried in the doubles (§2.4).
namespace robot_mode {
constexpr int kNoController = -1, kDisconnected = 0, kConfirmSafety = 1, kBooting = 2,
              kPowerOff = 3, kPowerOn = 4, kIdle = 5, kBackdrive = 6, kRunning = 7,
              kUpdatingFirmware = 8;
}
namespace safety_mode {
constexpr int kNormal = 1, kReduced = 2, kProtectiveStop = 3, kRecovery = 4, kSafeguardStop = 5,
              kSystemEmergencyStop = 6, kRobotEmergencyStop = 7, kViolation = 8, kFault = 9;
}
// Program state at 1052: not documented for 30003 (§10); the simulator and this adapter use
// RTDE runtime_state's numbering (1 stopped, 2 playing), and the adapter uses it only as a hint.
namespace program_state {
constexpr int kStopped = 1, kPlaying = 2;
}

const char* robot_mode_name(int mode);   // "RUNNING", ... as the dashboard spells them
const char* safety_mode_name(int mode);  // "NORMAL", "PROTECTIVE_STOP", ...

// A controller version "3.15", "5.11", ...
struct ControllerVersion {
  int major = 5;
  int minor = 11;
  bool e_series() const { return major >= 5; }
  double period_s() const { return e_series() ? 0.002 : 0.008; }
  std::string to_string() const;
};
// Throws core::InvalidArgument for text that is not "<major>.<minor>" with major 3 or 5.
ControllerVersion parse_version(const std::string& text);
// Packet size this version sends (table §2.2).
std::size_t packet_size_for(const ControllerVersion& version);

// Everything the layouts carry that a client uses. Fields a shorter layout lacks stay at
// their defaults and `has_*` says so.
struct RtState {
  std::size_t message_size = 0;
  double time_s = 0;
  std::array<double, 6> q_target_rad{};
  std::array<double, 6> qd_target_rad_s{};
  std::array<double, 6> q_actual_rad{};
  std::array<double, 6> qd_actual_rad_s{};
  std::array<double, 6> i_actual_a{};
  std::array<double, 6> tcp_pose_actual{};   // x, y, z [m], rx, ry, rz [rad] in base frame
  std::array<double, 6> tcp_speed_actual{};  // [m/s], [rad/s]
  std::array<double, 6> tcp_force{};         // [N], [Nm]
  std::array<double, 6> tcp_pose_target{};
  std::array<double, 6> tcp_speed_target{};
  double digital_input_bits = 0;
  std::array<double, 6> motor_temperatures_c{};
  double controller_timer_s = 0;
  int robot_mode = robot_mode::kNoController;
  std::array<int, 6> joint_modes{};
  int safety_mode = 0;
  std::array<double, 3> tool_accelerometer{};
  double speed_scaling = 0;
  double linear_momentum_norm = 0;
  double v_main = 0, v_robot = 0, i_robot = 0;
  std::array<double, 6> v_actual{};
  bool has_program_state = false;  // 3.2+
  double digital_outputs = 0;
  int program_state = 0;
  bool has_elbow = false;  // 3.5 / 5.0+
  std::array<double, 3> elbow_position_m{};
  std::array<double, 3> elbow_velocity_m_s{};
  bool has_safety_status = false;  // 3.10 / 5.4+
  int safety_status = 0;
  bool has_payload = false;  // 5.10+
  double payload_mass_kg = 0;
  std::array<double, 3> payload_cog_m{};
  std::array<double, 6> payload_inertia{};
  // RTDE only (the real-time packet has no such field): the speed slider, [0, 1].
  bool has_target_speed_fraction = false;
  double target_speed_fraction = 1.0;
};

enum class DecodeError {
  kNone,
  kTooShort,         // buffer shorter than the size field says, or than 4 bytes
  kSizeMismatch,     // size field != buffer length
  kUnsupportedSize,  // < 1044 (pre-3.0 layout) or beyond kMaxPlausibleSize
  kNotFinite,        // a field that must be finite is NaN/inf: corruption
  kBadEnum,          // a mode field is not an integer in its range: corruption
};
const char* to_string(DecodeError error);

// Decodes one whole message (size field included). Hot path: no allocation, no throw.
DecodeError decode(const std::uint8_t* data, std::size_t size, RtState& out);

// Encodes `state` in the layout of `size` bytes (one of kKnownSizes). Used by the simulator.
void encode(const RtState& state, std::size_t size, std::vector<std::uint8_t>& out);

// Big-endian helpers (exposed for tests and the simulator).
double read_be_double(const std::uint8_t* p);
void write_be_double(std::uint8_t* p, double v);
std::uint32_t read_be_u32(const std::uint8_t* p);
void write_be_u32(std::uint8_t* p, std::uint32_t v);

}  // namespace lamina::ur5::rt
