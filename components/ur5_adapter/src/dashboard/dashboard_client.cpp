#include "lamina/ur5/dashboard/dashboard_client.hpp"

#include "lamina/ur5/rt/rt_packet.hpp"

namespace lamina::ur5::dashboard {

int robot_mode_from_name(const std::string& name) {
  for (int m = -1; m <= 8; ++m) {
    if (name == rt::robot_mode_name(m)) return m;
  }
  return -2;
}

int safety_mode_from_name(const std::string& name) {
  for (int m = 1; m <= 13; ++m) {
    if (name == rt::safety_mode_name(m)) return m;
  }
  return -2;
}

DashboardClient::DashboardClient(std::string host, std::uint16_t port,
                                 std::chrono::milliseconds timeout)
    : host_(std::move(host)), port_(port), timeout_(timeout) {}

void DashboardClient::connect() {
  conn_ = comm::TcpConnection::connect(host_, port_, timeout_);
  std::string welcome;
  if (!conn_.read_line(welcome, timeout_)) {
    conn_.close();
    throw comm::TcpError("dashboard " + host_ + ":" + std::to_string(port_) +
                         ": no welcome line within " + std::to_string(timeout_.count()) + " ms");
  }
  if (welcome != kWelcome) {
    conn_.close();
    throw comm::TcpError("dashboard " + host_ + ":" + std::to_string(port_) +
                         ": unexpected welcome '" + welcome + "'");
  }
}

Result DashboardClient::raw(const std::string& command) {
  Result r;
  try {
    if (!conn_.is_open()) connect();
  } catch (const comm::TcpError& e) {
    r.reply = e.what();
    return r;
  }
  if (!conn_.send_all(command + "\n", timeout_)) {
    r.reply = "dashboard: sending '" + command + "' failed";
    return r;
  }
  if (!conn_.read_line(r.reply, timeout_)) {
    conn_.close();  // a late reply must not answer the next command
    r.reply = "dashboard: no reply to '" + command + "' within " +
              std::to_string(timeout_.count()) + " ms";
    return r;
  }
  r.ok = true;
  return r;
}

Result DashboardClient::expect(const std::string& command, const std::string& success) {
  Result r = raw(command);
  if (r.ok) r.ok = r.reply == success;
  return r;
}

namespace {
std::optional<int> parse_mode(const std::string& line, const std::string& prefix,
                              int (*from_name)(const std::string&)) {
  if (line.compare(0, prefix.size(), prefix) != 0) return std::nullopt;
  const int code = from_name(line.substr(prefix.size()));
  if (code == -2) return std::nullopt;
  return code;
}
}  // namespace

std::optional<int> parse_robot_mode_reply(const std::string& line) {
  return parse_mode(line, reply::kRobotmodePrefix, robot_mode_from_name);
}

std::optional<int> parse_safety_mode_reply(const std::string& line) {
  return parse_mode(line, reply::kSafetymodePrefix, safety_mode_from_name);
}

std::optional<bool> parse_running_reply(const std::string& line) {
  if (line == reply::kProgramRunningTrue) return true;
  if (line == reply::kProgramRunningFalse) return false;
  return std::nullopt;
}

std::optional<int> DashboardClient::robot_mode(std::string* reply_out) {
  const Result r = raw("robotmode");
  if (reply_out) *reply_out = r.reply;
  if (!r.ok) return std::nullopt;
  return parse_robot_mode_reply(r.reply);
}

std::optional<int> DashboardClient::safety_mode(std::string* reply_out) {
  const Result r = raw("safetymode");
  if (reply_out) *reply_out = r.reply;
  if (!r.ok) return std::nullopt;
  return parse_safety_mode_reply(r.reply);
}

std::optional<bool> DashboardClient::program_running(std::string* reply_out) {
  const Result r = raw("running");
  if (reply_out) *reply_out = r.reply;
  if (!r.ok) return std::nullopt;
  return parse_running_reply(r.reply);
}

}  // namespace lamina::ur5::dashboard
