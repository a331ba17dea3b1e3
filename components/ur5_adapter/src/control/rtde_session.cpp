#include "lamina/ur5/control/rtde_session.hpp"

#include <cmath>

namespace lamina::ur5::control {

namespace {

bool has_safety_status(const rtde::UrcontrolVersion& v) {
  return v.major > 5 || (v.major == 5 && v.minor >= 4) || (v.major == 3 && v.minor >= 10);
}

// The next package that is not a text message (those go to `texts`), within `timeout`.
rtde::Package next_reply(comm::TcpConnection& conn, rtde::PackageReader& reader,
                         std::chrono::milliseconds timeout, std::vector<rtde::TextMessage>& texts,
                         const char* step) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::uint8_t buf[4096];
  for (;;) {
    while (auto p = reader.next()) {
      if (p->type == rtde::PackageType::kTextMessage) {
        texts.push_back(rtde::parse_text_message(*p));
        continue;
      }
      if (p->type == rtde::PackageType::kDataPackage) continue;  // a late package of a pause
      return *p;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0)
      throw comm::TcpError(std::string("RTDE: no reply to ") + step + " within " +
                           std::to_string(timeout.count()) + " ms");
    const long n = conn.receive_some(buf, sizeof buf, left);
    if (n < 0) throw comm::TcpError(std::string("RTDE: connection closed during ") + step);
    if (n > 0) reader.feed(buf, static_cast<std::size_t>(n));
  }
}

void send(comm::TcpConnection& conn, const std::vector<std::uint8_t>& bytes,
          std::chrono::milliseconds timeout, const char* step) {
  if (!conn.send_all(bytes.data(), bytes.size(), timeout))
    throw comm::TcpError(std::string("RTDE: could not send ") + step);
}

bool finite6(const std::array<double, 6>& a) {
  for (double d : a)
    if (!std::isfinite(d)) return false;
  return true;
}

}  // namespace

std::vector<std::string> rtde_state_fields(const rtde::UrcontrolVersion& version) {
  std::vector<std::string> f = {
      "timestamp",     "actual_TCP_pose", "actual_TCP_speed",     "actual_TCP_force",
      "actual_q",      "actual_qd",       "robot_mode",           "safety_mode",
      "runtime_state", "speed_scaling",   "target_speed_fraction"};
  if (has_safety_status(version)) f.emplace_back("safety_status");
  return f;
}

const std::vector<std::string>& rtde_slider_fields() {
  static const std::vector<std::string> f = {"speed_slider_mask", "speed_slider_fraction"};
  return f;
}

double rtde_max_frequency_hz(const rtde::UrcontrolVersion& version) {
  return version.major >= 5 ? 500.0 : 125.0;
}

RtdeSessionInfo negotiate_rtde(comm::TcpConnection& conn, rtde::PackageReader& reader,
                               double frequency_hz, std::chrono::milliseconds timeout,
                               std::vector<rtde::TextMessage>& texts) {
  RtdeSessionInfo s;
  for (const std::uint16_t v : {std::uint16_t{2}, std::uint16_t{1}}) {
    send(conn, rtde::request_protocol_version(v), timeout, "the protocol request");
    if (rtde::parse_accepted(next_reply(conn, reader, timeout, texts, "the protocol request"),
                             rtde::PackageType::kRequestProtocolVersion)) {
      s.protocol = v;
      break;
    }
  }
  if (s.protocol == 0) throw rtde::RtdeError("RTDE: the controller refused protocols 2 and 1");
  send(conn, rtde::get_urcontrol_version(), timeout, "the version request");
  s.version = rtde::parse_urcontrol_version(
      next_reply(conn, reader, timeout, texts, "the version request"));
  const double max_hz = rtde_max_frequency_hz(s.version);
  if (frequency_hz < 0 || frequency_hz > max_hz)
    throw rtde::RtdeError("RTDE: output frequency " + std::to_string(frequency_hz) +
                          " Hz, but URControl " + std::to_string(s.version.major) + "." +
                          std::to_string(s.version.minor) + " sends at most " +
                          std::to_string(max_hz) + " Hz");
  // Protocol 1 has no frequency: the controller's own rate.
  s.frequency_hz = s.protocol >= 2 && frequency_hz > 0 ? frequency_hz : max_hz;
  const auto outputs = rtde_state_fields(s.version);
  send(conn, rtde::setup_outputs(s.protocol, s.frequency_hz, outputs), timeout,
       "the output recipe");
  try {
    s.outputs = rtde::parse_setup_reply(
        next_reply(conn, reader, timeout, texts, "the output recipe"), s.protocol, outputs);
  } catch (const rtde::RtdeError& e) {
    throw rtde::RtdeError(std::string("output recipe: ") + e.what());
  }
  send(conn, rtde::setup_inputs(rtde_slider_fields()), timeout, "the input recipe");
  try {
    s.inputs = rtde::parse_setup_reply(next_reply(conn, reader, timeout, texts, "the input recipe"),
                                       s.protocol, rtde_slider_fields());
  } catch (const rtde::RtdeError& e) {
    throw rtde::RtdeError(std::string("speed-slider input recipe: ") + e.what());
  }
  send(conn, rtde::start(), timeout, "START");
  if (!rtde::parse_accepted(next_reply(conn, reader, timeout, texts, "START"),
                            rtde::PackageType::kStart))
    throw rtde::RtdeError("RTDE: the controller refused START");
  return s;
}

std::vector<std::uint8_t> speed_slider_package(const RtdeSessionInfo& session, double fraction) {
  if (!(fraction >= 0.0 && fraction <= 1.0))
    throw rtde::RtdeError("speed slider fraction " + std::to_string(fraction) + " outside [0, 1]");
  return rtde::data_package(session.protocol, session.inputs,
                            {rtde::Value(std::uint32_t{1}), rtde::Value(fraction)});
}

bool rtde_to_state(const rtde::Recipe& outputs, const std::vector<rtde::Value>& values,
                   rt::RtState& out, std::string& why) {
  for (std::size_t i = 0; i < values.size() && i < outputs.names.size(); ++i) {
    const std::string& name = outputs.names[i];
    const rtde::Value& v = values[i];
    if (const auto* a = std::get_if<std::array<double, 6>>(&v)) {
      if (!finite6(*a)) {
        why = name + " is not finite";
        return false;
      }
      if (name == "actual_TCP_pose") out.tcp_pose_actual = *a;
      if (name == "actual_TCP_speed") out.tcp_speed_actual = *a;
      if (name == "actual_TCP_force") out.tcp_force = *a;
      if (name == "actual_q") out.q_actual_rad = *a;
      if (name == "actual_qd") out.qd_actual_rad_s = *a;
    } else if (const auto* d = std::get_if<double>(&v)) {
      if (!std::isfinite(*d)) {
        why = name + " is not finite";
        return false;
      }
      if (name == "timestamp") out.time_s = *d;
      if (name == "speed_scaling") out.speed_scaling = *d;
      if (name == "target_speed_fraction") {
        out.has_target_speed_fraction = true;
        out.target_speed_fraction = *d;
      }
    } else if (const auto* n = std::get_if<std::int32_t>(&v)) {
      if (name == "robot_mode") {
        if (*n < rt::robot_mode::kNoController || *n > rt::robot_mode::kUpdatingFirmware) {
          why = "robot_mode " + std::to_string(*n) + " is not a robot mode";
          return false;
        }
        out.robot_mode = *n;
      }
      if (name == "safety_mode" || name == "safety_status") {
        if (*n < rt::safety_mode::kNormal || *n > 11) {
          why = name + " " + std::to_string(*n) + " is not a safety mode";
          return false;
        }
        if (name == "safety_mode") out.safety_mode = *n;
        if (name == "safety_status") {
          out.has_safety_status = true;
          out.safety_status = *n;
        }
      }
    } else if (const auto* u = std::get_if<std::uint32_t>(&v)) {
      if (name == "runtime_state") {
        if (*u > 5) {
          why = "runtime_state " + std::to_string(*u) + " is not a runtime state";
          return false;
        }
        out.has_program_state = true;
        out.program_state = *u == 2 ? rt::program_state::kPlaying : rt::program_state::kStopped;
      }
    }
  }
  return true;
}

}  // namespace lamina::ur5::control
