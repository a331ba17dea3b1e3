// Client of the UR dashboard server (port 29999): one ASCII command line in, one reply line out,
// after the welcome line "Connected: Universal Robots Dashboard Server". Every command checks
// the exact success reply from the reference notes (§4.2); anything else is a failure whose
// reply text is returned for the log. A reply that does not come within the timeout closes the
// connection (a late reply would otherwise be read as the answer to the next command), and the
// next command reconnects.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "lamina/ur5/comm/tcp.hpp"

namespace lamina::ur5::dashboard {

constexpr char kWelcome[] = "Connected: Universal Robots Dashboard Server";

// Exact success replies.
namespace reply {
constexpr char kPoweringOn[] = "Powering on";
constexpr char kPoweringOff[] = "Powering off";
constexpr char kBrakeReleasing[] = "Brake releasing";
constexpr char kStopped[] = "Stopped";
constexpr char kProtectiveStopReleasing[] = "Protective stop releasing";
constexpr char kUnlockTooEarly[] =
    "Cannot unlock protective stop until 5s after occurrence. Always inspect cause of protective "
    "stop before unlocking";
constexpr char kClosingSafetyPopup[] = "closing safety popup";
constexpr char kRobotmodePrefix[] = "Robotmode: ";
constexpr char kSafetymodePrefix[] = "Safetymode: ";
constexpr char kProgramRunningTrue[] = "Program running: true";
constexpr char kProgramRunningFalse[] = "Program running: false";
constexpr char kDisconnected[] = "Disconnected";
}  // namespace reply

// Robot / safety mode names as the dashboard prints them -> codes (-2 when unknown).
int robot_mode_from_name(const std::string& name);
int safety_mode_from_name(const std::string& name);

// The replies to "robotmode", "safetymode" and "running", parsed; nullopt for any other line.
// Pure functions of outside bytes (unit-tested and fuzzed, fuzz/README.md).
std::optional<int> parse_robot_mode_reply(const std::string& line);
std::optional<int> parse_safety_mode_reply(const std::string& line);
std::optional<bool> parse_running_reply(const std::string& line);

struct Result {
  bool ok = false;
  std::string reply;  // the line the server sent, or a description of the transport failure
};

class DashboardClient {
 public:
  DashboardClient(std::string host, std::uint16_t port, std::chrono::milliseconds timeout);

  // Connects and checks the welcome line; throws comm::TcpError on failure.
  void connect();
  bool connected() const { return conn_.is_open(); }
  void disconnect() noexcept { conn_.close(); }

  // Sends one line and returns the reply line (connecting first if needed). ok == false only
  // for transport failures here; the typed commands below also check the reply text.
  Result raw(const std::string& command);

  Result power_on() { return expect("power on", reply::kPoweringOn); }
  Result power_off() { return expect("power off", reply::kPoweringOff); }
  Result brake_release() { return expect("brake release", reply::kBrakeReleasing); }
  Result stop() { return expect("stop", reply::kStopped); }
  Result unlock_protective_stop() {
    return expect("unlock protective stop", reply::kProtectiveStopReleasing);
  }
  Result close_safety_popup() { return expect("close safety popup", reply::kClosingSafetyPopup); }
  // Mode codes parsed from "Robotmode: RUNNING" / "Safetymode: NORMAL"; nullopt on failure.
  std::optional<int> robot_mode(std::string* reply_out = nullptr);
  std::optional<int> safety_mode(std::string* reply_out = nullptr);
  std::optional<bool> program_running(std::string* reply_out = nullptr);

 private:
  Result expect(const std::string& command, const std::string& success);

  std::string host_;
  std::uint16_t port_;
  std::chrono::milliseconds timeout_;
  comm::TcpConnection conn_;
};

}  // namespace lamina::ur5::dashboard
