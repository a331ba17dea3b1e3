// The arm as the UR5 simulator itself reports it, seen by a second client on its real-time port
// (30003 protocol, like the adapter's own connection): the whole-bench runs judge "the arm
// stands still" by what the controller streams, not by what the components say. Only for
// simulators this process can reach on 127.0.0.1 (not inside another network namespace).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <Eigen/Core>

namespace lamina::testing {

// What the simulator streams, as a second real-time client sees it.
struct ArmSample {
  std::int64_t received_ns = 0;  // core::monotonic_ns() at the watcher
  double controller_time_s = 0;
  Eigen::Vector3d tcp_m = Eigen::Vector3d::Zero();
  double speed_m_s = 0;
  bool playing = false;
  int robot_mode = 0;
  int safety_mode = 0;
};

class ArmWatcher {
 public:
  ArmWatcher() = default;
  ~ArmWatcher();
  void start(std::uint16_t rt_port);
  void stop();
  std::vector<ArmSample> samples_since(std::int64_t since_ns) const;
  std::optional<ArmSample> latest() const;
  // received_ns - controller time for the least delayed packet in [since, until]: maps the
  // simulator's clock onto the harness's.
  std::optional<std::int64_t> clock_offset_ns(std::int64_t since_ns, std::int64_t until_ns) const;
  // Standstill: |v| < `speed_m_s` with no program playing for `hold` in a row, starting at
  // or after since_ns; returns the first sample of that run.
  std::optional<ArmSample> standstill_after(
      std::int64_t since_ns, double speed_m_s = 1e-4,
      std::chrono::milliseconds hold = std::chrono::milliseconds(20)) const;
  std::optional<ArmSample> wait_standstill(std::int64_t since_ns,
                                           std::chrono::milliseconds timeout) const;
  bool wait_moving(double speed_m_s, std::chrono::milliseconds timeout) const;
  bool connected() const { return connected_; }

 private:
  void run(std::uint16_t port);
  mutable std::mutex m_;
  std::vector<ArmSample> samples_;
  std::atomic<bool> running_{false};
  std::atomic<bool> connected_{false};
  std::thread thread_;
};

}  // namespace lamina::testing
