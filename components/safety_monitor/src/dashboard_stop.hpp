// The monitor's own path to the arm: UR's dashboard server (port 29999) accepts several
// clients, so the monitor sends `stop` (and `power off` where the rule demands) itself, beside
// the StopCommand the UR5 adapter turns into stopl. Without it a dead adapter would leave the
// arm running its program: a UR keeps executing a program sent over 30002/30003 when that
// client goes away. Runs on its own thread, so a slow or absent dashboard never delays the
// monitor's checks; the newest request wins (a power off is never downgraded to a stop).
#pragma once

#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace lamina::safety_monitor {

class DashboardStop {
 public:
  using LogFn = std::function<void(bool ok, const std::string& line)>;
  DashboardStop(std::string host, int port, int timeout_ms, LogFn log);
  ~DashboardStop();
  DashboardStop(const DashboardStop&) = delete;
  DashboardStop& operator=(const DashboardStop&) = delete;

  void request(bool power_off, const std::string& why);

 private:
  void run();
  // One dashboard session: connect, welcome line, command, reply. Empty string on success.
  std::string send(const std::string& command, std::string& reply) const;

  std::string host_;
  int port_;
  int timeout_ms_;
  LogFn log_;
  std::mutex m_;
  std::condition_variable cv_;
  bool pending_ = false, pending_power_off_ = false, stop_ = false;
  std::string pending_why_;
  std::thread thread_;
};

}  // namespace lamina::safety_monitor
