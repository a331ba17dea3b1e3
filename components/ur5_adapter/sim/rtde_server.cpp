#include "rtde_server.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

namespace lamina::sim::ur5 {

namespace rtde = lamina::ur5::rtde;
namespace rt = lamina::ur5::rt;

enum class RtdeSession::Source : std::uint8_t {
  kTimestamp,
  kActualQ,
  kActualQd,
  kTargetQ,
  kActualTcpPose,
  kActualTcpSpeed,
  kActualTcpForce,
  kTargetTcpPose,
  kTargetTcpSpeed,
  kRobotMode,
  kJointMode,
  kSafetyMode,
  kSafetyStatus,
  kRuntimeState,
  kSpeedScaling,
  kTargetSpeedFraction,
  kDigitalInputs,
  kDigitalOutputs,
  kRobotStatusBits,
  kSafetyStatusBits,
  kOutputBits0,
  kOutputBits32,
  kOutputInt,
  kOutputDouble,
};

namespace {

using Source = RtdeSession::Source;

// Every output name of the controller's table maps to a source; output registers carry their
// index. Nothing in the simulator writes output registers (no write_output_*_register in the
// scripts it runs), so they read 0 as on a controller whose program never sets them.
bool source_for(const std::string& name, Source& source, int& index) {
  static const std::map<std::string, Source> fixed = {
      {"timestamp", Source::kTimestamp},
      {"actual_q", Source::kActualQ},
      {"actual_qd", Source::kActualQd},
      {"target_q", Source::kTargetQ},
      {"actual_TCP_pose", Source::kActualTcpPose},
      {"actual_TCP_speed", Source::kActualTcpSpeed},
      {"actual_TCP_force", Source::kActualTcpForce},
      {"target_TCP_pose", Source::kTargetTcpPose},
      {"target_TCP_speed", Source::kTargetTcpSpeed},
      {"robot_mode", Source::kRobotMode},
      {"joint_mode", Source::kJointMode},
      {"safety_mode", Source::kSafetyMode},
      {"safety_status", Source::kSafetyStatus},
      {"runtime_state", Source::kRuntimeState},
      {"speed_scaling", Source::kSpeedScaling},
      {"target_speed_fraction", Source::kTargetSpeedFraction},
      {"actual_digital_input_bits", Source::kDigitalInputs},
      {"actual_digital_output_bits", Source::kDigitalOutputs},
      {"robot_status_bits", Source::kRobotStatusBits},
      {"safety_status_bits", Source::kSafetyStatusBits},
      {"output_bit_registers0_to_31", Source::kOutputBits0},
      {"output_bit_registers32_to_63", Source::kOutputBits32},
  };
  index = 0;
  if (const auto it = fixed.find(name); it != fixed.end()) {
    source = it->second;
    return true;
  }
  for (const auto& [prefix, s] :
       {std::pair<std::string, Source>{"output_int_register_", Source::kOutputInt},
        {"output_double_register_", Source::kOutputDouble}}) {
    if (name.rfind(prefix, 0) == 0 && rtde::output_field_type(name)) {
      source = s;
      index = std::stoi(name.substr(prefix.size()));
      return true;
    }
  }
  return false;
}

// RTDE runtime_state: 1 stopped, 2 playing (UR's numbering; 0 stopping, 3-5 pause states).
std::uint32_t runtime_state(const rt::RtState& s) {
  return s.program_state == rt::program_state::kPlaying ? 2u : 1u;
}

// robot_status_bits: 0 power on, 1 program running, 2 teach button, 3 power button.
std::uint32_t robot_status_bits(const rt::RtState& s) {
  const bool powered = s.robot_mode == rt::robot_mode::kRunning ||
                       s.robot_mode == rt::robot_mode::kIdle ||
                       s.robot_mode == rt::robot_mode::kPowerOn;
  return (powered ? 1u : 0u) | (s.program_state == rt::program_state::kPlaying ? 2u : 0u);
}

// safety_status_bits: 0 normal, 1 reduced, 2 protective stop, 3 recovery, 4 safeguard stop,
// 5 system e-stop, 6 robot e-stop, 7 emergency stop, 8 violation, 9 fault.
std::uint32_t safety_status_bits(int safety_mode) {
  namespace sm = rt::safety_mode;
  switch (safety_mode) {
    case sm::kNormal:
      return 1u << 0;
    case sm::kReduced:
      return 1u << 1;
    case sm::kProtectiveStop:
      return 1u << 2;
    case sm::kRecovery:
      return 1u << 3;
    case sm::kSafeguardStop:
      return 1u << 4;
    case sm::kSystemEmergencyStop:
      return (1u << 5) | (1u << 7);
    case sm::kRobotEmergencyStop:
      return (1u << 6) | (1u << 7);
    case sm::kViolation:
      return 1u << 8;
    case sm::kFault:
      return 1u << 9;
  }
  return 0;
}

std::array<std::int32_t, 6> ints6(const std::array<int, 6>& a) {
  std::array<std::int32_t, 6> out{};
  for (std::size_t i = 0; i < 6; ++i) out[i] = a[i];
  return out;
}

void append(std::vector<std::uint8_t>& out, const std::vector<std::uint8_t>& bytes) {
  out.insert(out.end(), bytes.begin(), bytes.end());
}

}  // namespace

void RtdeSession::warn(const std::string& text, std::vector<std::uint8_t>& out) const {
  if (protocol_ < 2) return;  // protocol 1 has no text message from the controller's side
  rtde::TextMessage m;
  m.message = text.substr(0, 255);
  m.source = "RTDE";
  m.level = 2;
  append(out, rtde::text_message(m));
}

void RtdeSession::handle(const rtde::Package& p, const RtdeServerConfig& config, RtdeInputs& inputs,
                         std::vector<std::uint8_t>& out) {
  switch (p.type) {
    case rtde::PackageType::kRequestProtocolVersion: {
      const std::uint16_t v = rtde::parse_protocol_request(p);
      const bool ok = v >= 1 && v <= config.max_protocol && !started_;
      if (ok) protocol_ = v;
      append(out, rtde::reply_accepted(p.type, ok));
      return;
    }
    case rtde::PackageType::kGetUrcontrolVersion:
      append(out, rtde::reply_urcontrol_version(config.version));
      return;
    case rtde::PackageType::kSetupOutputs:
      setup_outputs(p, config, out);
      return;
    case rtde::PackageType::kSetupInputs:
      setup_inputs(p, inputs, out);
      return;
    case rtde::PackageType::kStart: {
      // A start with no recipe at all has nothing to do: refused, as UR's controller does.
      const bool ok = !outputs_.empty() || !inputs_.empty();
      if (ok) started_ = true;
      append(out, rtde::reply_accepted(p.type, ok));
      return;
    }
    case rtde::PackageType::kPause:
      started_ = false;
      append(out, rtde::reply_accepted(p.type, true));
      return;
    case rtde::PackageType::kDataPackage:
      apply_inputs(p, inputs, out);
      return;
    case rtde::PackageType::kTextMessage:
      rtde::parse_text_message(p);  // a client may log to the controller; checked, not kept
      return;
  }
}

void RtdeSession::setup_outputs(const rtde::Package& p, const RtdeServerConfig& config,
                                std::vector<std::uint8_t>& out) {
  const rtde::OutputsRequest req = rtde::parse_setup_outputs_request(p, protocol_);
  std::vector<std::string> answers;
  Output o;
  bool ok = true;
  for (const auto& name : req.names) {
    Source s{};
    int index = 0;
    const auto type = rtde::output_field_type(name);
    if (!type || config.unavailable_outputs.count(name) || !source_for(name, s, index)) {
      answers.emplace_back("NOT_FOUND");
      ok = false;
      continue;
    }
    answers.emplace_back(rtde::type_name(*type));
    o.recipe.names.push_back(name);
    o.recipe.types.push_back(*type);
    o.sources.push_back(s);
    o.register_index.push_back(index);
  }
  const double f = req.frequency_hz == 0 ? config.max_frequency_hz : req.frequency_hz;
  std::string why;
  if (!(f > 0 && f <= config.max_frequency_hz)) {
    why = "output frequency " + std::to_string(req.frequency_hz) + " Hz outside (0, " +
          std::to_string(config.max_frequency_hz) + "]";
  } else if (started_) {
    why = "setup while started: pause first";
  } else if (protocol_ < 2 && !outputs_.empty()) {
    why = "protocol 1 takes one output recipe";
  } else if (next_recipe_id_ == 0) {
    why = "no recipe id left";
  }
  if (!why.empty()) {
    warn("output recipe refused: " + why, out);
    ok = false;
  }
  const std::uint8_t id = ok ? next_recipe_id_ : 0;
  append(out, rtde::reply_setup_answers(p.type, protocol_, id, answers));
  if (protocol_ < 2 && !why.empty()) return;  // no id to refuse with; the client sees no data
  if (!ok) return;
  ++next_recipe_id_;
  o.recipe.id = id;
  o.divisor = static_cast<std::uint64_t>(std::max(1.0, std::round(config.max_frequency_hz / f)));
  o.values.resize(o.recipe.types.size());
  outputs_.push_back(std::move(o));
}

void RtdeSession::setup_inputs(const rtde::Package& p, RtdeInputs& inputs,
                               std::vector<std::uint8_t>& out) {
  const auto names = rtde::parse_setup_inputs_request(p);
  std::vector<std::string> answers;
  Input in;
  bool ok = !started_ && next_recipe_id_ != 0;
  for (const auto& name : names) {
    const auto type = rtde::input_field_type(name);
    if (!type) {
      answers.emplace_back("NOT_FOUND");
      ok = false;
      continue;
    }
    const auto owner = inputs.owner.find(name);
    if (owner != inputs.owner.end() && owner->second != id_) {
      answers.emplace_back("IN_USE");
      ok = false;
      continue;
    }
    answers.emplace_back(rtde::type_name(*type));
    in.recipe.names.push_back(name);
    in.recipe.types.push_back(*type);
  }
  const std::uint8_t id = ok ? next_recipe_id_ : 0;
  append(out, rtde::reply_setup_answers(p.type, protocol_, id, answers));
  if (!ok) return;
  ++next_recipe_id_;
  in.recipe.id = id;
  for (const auto& name : in.recipe.names) inputs.owner[name] = id_;
  inputs_.push_back(std::move(in));
}

void RtdeSession::apply_inputs(const rtde::Package& p, RtdeInputs& inputs,
                               std::vector<std::uint8_t>& out) {
  const Input* in = nullptr;
  if (protocol_ >= 2) {
    const std::uint8_t id = rtde::data_package_recipe_id(p);
    for (const auto& i : inputs_)
      if (i.recipe.id == id) in = &i;
    if (!in) {
      warn("input package for recipe " + std::to_string(id) + ", which is not an input recipe",
           out);
      return;
    }
  } else if (!inputs_.empty()) {
    in = &inputs_.front();
  } else {
    return;
  }
  const auto values = rtde::parse_data_package(p, protocol_, in->recipe);
  if (!started_) {
    warn("input package before start: ignored", out);
    return;
  }
  std::uint32_t slider_mask = 0;
  double slider = inputs.speed_slider_fraction;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::string& name = in->recipe.names[i];
    if (name == "speed_slider_mask") {
      slider_mask = std::get<std::uint32_t>(values[i]);
    } else if (name == "speed_slider_fraction") {
      slider = std::get<double>(values[i]);
    } else if (name == "input_bit_registers0_to_31") {
      inputs.bit_registers_0_31 = std::get<std::uint32_t>(values[i]);
    } else if (name == "input_bit_registers32_to_63") {
      inputs.bit_registers_32_63 = std::get<std::uint32_t>(values[i]);
    } else if (name.rfind("input_int_register_", 0) == 0) {
      inputs.int_registers[static_cast<std::size_t>(std::stoi(name.substr(19)))] =
          std::get<std::int32_t>(values[i]);
    } else if (name.rfind("input_double_register_", 0) == 0) {
      inputs.double_registers[static_cast<std::size_t>(std::stoi(name.substr(22)))] =
          std::get<double>(values[i]);
    }
  }
  if (slider_mask & 1u) {
    if (!(slider >= 0.0 && slider <= 1.0)) {
      warn("speed_slider_fraction " + std::to_string(slider) + " outside [0, 1]: ignored", out);
      return;
    }
    inputs.speed_slider_fraction = slider;
    ++inputs.slider_updates;
  }
}

void RtdeSession::append_outputs(std::uint64_t tick, const rt::RtState& s, const RtdeInputs& inputs,
                                 bool corrupt, std::vector<std::uint8_t>& out) {
  if (!started_) return;
  auto vec6 = [](const std::array<double, 6>& a) { return rtde::Value(a); };
  for (auto& o : outputs_) {
    if (tick % o.divisor != 0) continue;
    for (std::size_t i = 0; i < o.sources.size(); ++i) {
      rtde::Value& v = o.values[i];
      switch (o.sources[i]) {
        case Source::kTimestamp:
          v = s.time_s;
          break;
        case Source::kActualQ:
          v = vec6(s.q_actual_rad);
          break;
        case Source::kActualQd:
          v = vec6(s.qd_actual_rad_s);
          break;
        case Source::kTargetQ:
          v = vec6(s.q_target_rad);
          break;
        case Source::kActualTcpPose:
          v = vec6(s.tcp_pose_actual);
          break;
        case Source::kActualTcpSpeed:
          v = vec6(s.tcp_speed_actual);
          break;
        case Source::kActualTcpForce:
          v = vec6(s.tcp_force);
          break;
        case Source::kTargetTcpPose:
          v = vec6(s.tcp_pose_target);
          break;
        case Source::kTargetTcpSpeed:
          v = vec6(s.tcp_speed_target);
          break;
        case Source::kRobotMode:
          v = static_cast<std::int32_t>(s.robot_mode);
          break;
        case Source::kJointMode:
          v = ints6(s.joint_modes);
          break;
        case Source::kSafetyMode:
          v = static_cast<std::int32_t>(s.safety_mode);
          break;
        case Source::kSafetyStatus:
          v = static_cast<std::int32_t>(s.safety_status);
          break;
        case Source::kRuntimeState:
          v = runtime_state(s);
          break;
        case Source::kSpeedScaling:
          v = s.speed_scaling;
          break;
        case Source::kTargetSpeedFraction:
          v = inputs.speed_slider_fraction;
          break;
        case Source::kDigitalInputs:
          v = static_cast<std::uint64_t>(s.digital_input_bits);
          break;
        case Source::kDigitalOutputs:
          v = static_cast<std::uint64_t>(s.digital_outputs);
          break;
        case Source::kRobotStatusBits:
          v = robot_status_bits(s);
          break;
        case Source::kSafetyStatusBits:
          v = safety_status_bits(s.safety_mode);
          break;
        case Source::kOutputBits0:
        case Source::kOutputBits32:
          v = std::uint32_t{0};
          break;
        case Source::kOutputInt:
          v = std::int32_t{0};
          break;
        case Source::kOutputDouble:
          v = 0.0;
          break;
      }
    }
    rtde::data_package_into(protocol_, o.recipe, o.values, o.bytes);
    if (corrupt) {
      const std::size_t from = protocol_ >= 2 ? 4 : 3;
      for (std::size_t i = from; i < o.bytes.size(); ++i) o.bytes[i] = 0xFF;
    }
    out.insert(out.end(), o.bytes.begin(), o.bytes.end());
  }
}

void RtdeSession::release(RtdeInputs& inputs) const {
  for (auto it = inputs.owner.begin(); it != inputs.owner.end();) {
    it = it->second == id_ ? inputs.owner.erase(it) : std::next(it);
  }
}

}  // namespace lamina::sim::ur5
