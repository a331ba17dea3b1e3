#include "arm_watcher.hpp"

#include <cmath>

#include "lamina/core/clock.hpp"
#include "lamina/ur5/comm/stream_framer.hpp"
#include "lamina/ur5/comm/tcp.hpp"
#include "lamina/ur5/rt/rt_packet.hpp"
#include "poll.hpp"

using namespace std::chrono_literals;

namespace lamina::testing {

ArmWatcher::~ArmWatcher() { stop(); }

void ArmWatcher::start(std::uint16_t rt_port) {
  running_ = true;
  thread_ = std::thread([this, rt_port] { run(rt_port); });
}

void ArmWatcher::stop() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
}

void ArmWatcher::run(std::uint16_t port) {
  using namespace lamina::ur5;
  while (running_) {
    comm::TcpConnection conn;
    try {
      conn = comm::TcpConnection::connect("127.0.0.1", port, 500ms);
    } catch (const std::exception&) {
      std::this_thread::sleep_for(20ms);
      continue;
    }
    connected_ = true;
    comm::StreamFramer framer(1044, 4096);
    std::uint8_t buf[16384];
    while (running_) {
      const auto n = conn.receive_some(buf, sizeof buf, 100ms);
      if (n < 0) break;
      if (n == 0) continue;
      const std::int64_t now = core::monotonic_ns();
      framer.feed(buf, static_cast<std::size_t>(n));
      const std::uint8_t* msg = nullptr;
      std::size_t size = 0;
      while (framer.next(msg, size)) {
        rt::RtState s;
        if (rt::decode(msg, size, s) != rt::DecodeError::kNone) {
          framer.reject_last();  // corrupted on purpose by a fault: the arm's state is unknown here
          continue;
        }
        framer.accept_last();
        ArmSample a;
        a.received_ns = now;
        a.controller_time_s = s.time_s;
        a.tcp_m = Eigen::Vector3d(s.tcp_pose_actual[0], s.tcp_pose_actual[1], s.tcp_pose_actual[2]);
        a.speed_m_s =
            Eigen::Vector3d(s.tcp_speed_actual[0], s.tcp_speed_actual[1], s.tcp_speed_actual[2])
                .norm();
        a.playing = s.has_program_state && s.program_state == rt::program_state::kPlaying;
        a.robot_mode = s.robot_mode;
        a.safety_mode = s.safety_mode;
        std::lock_guard<std::mutex> lock(m_);
        samples_.push_back(a);
      }
    }
    connected_ = false;
  }
}

std::vector<ArmSample> ArmWatcher::samples_since(std::int64_t since_ns) const {
  std::lock_guard<std::mutex> lock(m_);
  std::vector<ArmSample> out;
  for (const auto& s : samples_) {
    if (s.received_ns >= since_ns) out.push_back(s);
  }
  return out;
}

std::optional<std::int64_t> ArmWatcher::clock_offset_ns(std::int64_t since_ns,
                                                        std::int64_t until_ns) const {
  std::lock_guard<std::mutex> lock(m_);
  std::optional<std::int64_t> best;
  for (const auto& s : samples_) {
    if (s.received_ns < since_ns || s.received_ns > until_ns) continue;
    const auto off =
        s.received_ns - static_cast<std::int64_t>(std::llround(s.controller_time_s * 1e9));
    if (!best || off < *best) best = off;
  }
  return best;
}

std::optional<ArmSample> ArmWatcher::latest() const {
  std::lock_guard<std::mutex> lock(m_);
  if (samples_.empty()) return std::nullopt;
  return samples_.back();
}

std::optional<ArmSample> ArmWatcher::standstill_after(std::int64_t since_ns, double speed_m_s,
                                                      std::chrono::milliseconds hold) const {
  std::lock_guard<std::mutex> lock(m_);
  std::optional<ArmSample> run_start;
  for (const auto& s : samples_) {
    if (s.received_ns < since_ns) continue;
    const bool still = s.speed_m_s < speed_m_s && !s.playing;
    if (!still) {
      run_start.reset();
      continue;
    }
    if (!run_start) run_start = s;
    if (s.controller_time_s - run_start->controller_time_s >=
        std::chrono::duration<double>(hold).count())
      return run_start;
  }
  return std::nullopt;
}

std::optional<ArmSample> ArmWatcher::wait_standstill(std::int64_t since_ns,
                                                     std::chrono::milliseconds timeout) const {
  std::optional<ArmSample> r;
  poll_until([&] { return (r = standstill_after(since_ns)).has_value(); }, timeout);
  return r;
}

bool ArmWatcher::wait_moving(double speed_m_s, std::chrono::milliseconds timeout) const {
  return poll_until(
      [&] {
        const auto s = latest();
        return s && s->playing && s->speed_m_s > speed_m_s;
      },
      timeout);
}

}  // namespace lamina::testing
