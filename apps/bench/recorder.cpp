// `lamina bench recorder`: the flight recorder under the bench's telemetry load — RobotState
// at 500 Hz, ToolPose for two tools at 60 Hz, heartbeats — published by this process while
// `lamina record` runs as its own process. Prints the recorder's CPU share beside the
// publisher's (same run, same load), the recording's bytes per minute, and over N trials the
// data lost when the recorder is killed with SIGKILL (time from the last recorded sample to
// the kill, and RobotState samples published before the kill but not in the file).
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "lamina/bench/recorder.hpp"
#include "bench.hpp"
#include "lamina/core/child_process.hpp"
#include "lamina/core/percentile.hpp"
#include "lamina/core/clock.hpp"
#include "lamina/core/host.hpp"
#include "lamina/recorder/decode.hpp"
#include "lamina/recorder/recording.hpp"
#include "robotPubSubTypes.h"
#include "trackerPubSubTypes.h"

namespace lamina::bench {

namespace {

// The load: what the bench's adapters publish.
class TelemetryLoad : public core::Component {
 public:
  explicit TelemetryLoad(core::ComponentContext ctx) : Component(std::move(ctx)) {
    state_ = &declare_output<lamina::RobotStatePubSubType>("lamina/robot/state", "telemetry");
    pose_ = &declare_output<lamina::ToolPosePubSubType>("lamina/tracker/tool_pose", "telemetry");
    add_timer(std::chrono::microseconds(2000), [this] {
      lamina::RobotState s;
      s.controller_time_s(static_cast<double>(++ticks_) * 0.002);
      for (int i = 0; i < 6; ++i)
        s.joint_positions_rad()[i] = 0.1 * i + 1e-4 * static_cast<double>(ticks_ % 1000);
      s.tcp_position_m()[0] = 0.4;
      s.robot_mode(7);
      s.safety_mode(1);
      s.connected(true);
      state_->publish(s);
      last_state_seq = ticks_;
      last_state_ns = core::monotonic_ns();
    });
    add_timer(std::chrono::nanoseconds(16666667), [this] {
      for (const char* tool : {"M_B", "M_R"}) {
        lamina::ToolPose p;
        p.tool_id(tool);
        p.status(lamina::TOOL_VALID);
        p.frame_number(++frames_);
        p.pose_camera().position_mm().x(100.0 + static_cast<double>(frames_ % 100));
        p.rms_error_mm(0.1);
        pose_->publish(p);
      }
    });
  }
  std::atomic<std::uint64_t> last_state_seq{0};
  std::atomic<std::int64_t> last_state_ns{0};

 private:
  core::Output<lamina::RobotState>* state_ = nullptr;
  core::Output<lamina::ToolPose>* pose_ = nullptr;
  std::uint64_t ticks_ = 0;
  std::uint32_t frames_ = 0;
};

// utime + stime of a process, seconds.
double cpu_seconds(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');
  if (close == std::string::npos) return 0;
  std::istringstream is(text.substr(close + 2));
  std::string field;
  double utime = 0, stime = 0;
  for (int i = 3; i <= 15 && is >> field; ++i) {
    if (i == 14) utime = std::stod(field);
    if (i == 15) stime = std::stod(field);
  }
  return (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

bool wait_for_samples(const std::string& path, std::chrono::seconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    if (std::filesystem::exists(path)) {
      try {
        recorder::RecordingReader r(path);
        bool any = false;
        r.for_each({"lamina/robot/state"}, [&](const recorder::RecordedSample&) {
          any = true;
          return false;
        });
        if (any) return true;
      } catch (const recorder::RecordingError&) {}
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

}  // namespace

int run_bench_recorder(const RecorderBenchOptions& o, std::ostream& out, std::ostream& err) {
  const std::string self = core::self_executable();
  const int domain = o.domain >= 0 ? o.domain : 100 + static_cast<int>(getpid() % 100);
  const std::string dir = "/tmp/lamina_bench_recorder_" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  core::ComponentRegistry registry;
  registry.add<TelemetryLoad>("telemetry_load", "500 Hz RobotState + 2 x 60 Hz ToolPose");
  core::HostOptions ho;
  ho.domain_id = domain;
  ho.participant_name = "bench_recorder_load";
  core::Host host(ho);
  auto& load = dynamic_cast<TelemetryLoad&>(host.add(
      registry, core::ComponentSpec{"load", "telemetry_load", YAML::Node(YAML::NodeType::Map)}));
  host.configure_all();
  host.start_all();
  const std::string dom = std::to_string(domain);

  // 1. CPU and bytes over the measured window.
  const std::string cpu_db = dir + "/cpu.db";
  core::ChildProcess rec({self, "record", cpu_db, "--domain", dom}, dir + "/record.log");
  if (!wait_for_samples(cpu_db, std::chrono::seconds(20))) {
    err << "bench recorder: nothing recorded within 20 s:\n" << rec.log();
    return 1;
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const double rec_cpu0 = cpu_seconds(rec.pid()), pub_cpu0 = cpu_seconds(getpid());
  const auto t0 = std::chrono::steady_clock::now();
  err << "bench recorder: measuring " << o.duration_s << " s under load\n";
  std::this_thread::sleep_for(std::chrono::duration<double>(o.duration_s));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double rec_cpu = (cpu_seconds(rec.pid()) - rec_cpu0) / wall,
               pub_cpu = (cpu_seconds(getpid()) - pub_cpu0) / wall;
  rec.terminate();
  rec.wait(std::chrono::seconds(10));
  std::uint64_t samples = 0, payload = 0;
  std::int64_t first = 0, last = 0;
  {
    recorder::RecordingReader r(cpu_db);
    r.for_each({}, [&](const recorder::RecordedSample& s) {
      if (first == 0) first = s.reception_monotonic_ns;
      last = s.reception_monotonic_ns;
      ++samples;
      payload += s.cdr.size();
      return true;
    });
  }
  const double recorded_s = static_cast<double>(last - first) * 1e-9;
  const double file_bytes = static_cast<double>(std::filesystem::file_size(cpu_db));

  // 2. kill -9 trials.
  std::vector<double> loss_ms, lost_states;
  for (int t = 0; t < o.trials; ++t) {
    const std::string db = dir + "/kill" + std::to_string(t) + ".db";
    core::ChildProcess k({self, "record", db, "--domain", dom},
                         dir + "/kill" + std::to_string(t) + ".log");
    if (!wait_for_samples(db, std::chrono::seconds(20))) {
      err << "bench recorder: trial " << t << " recorded nothing:\n" << k.log();
      return 1;
    }
    // A random point in the commit cycle: 0.5 s plus a varying offset.
    std::this_thread::sleep_for(std::chrono::milliseconds(500 + (t * 37) % 100));
    const std::uint64_t seq_at_kill = load.last_state_seq.load();
    const std::int64_t kill_ns = core::monotonic_ns();
    k.kill_hard();
    k.wait(std::chrono::seconds(5));
    std::int64_t last_rx = 0;
    std::uint64_t last_seq = 0;
    recorder::RecordingReader r(db);
    r.for_each({}, [&](const recorder::RecordedSample& s) {
      last_rx = std::max(last_rx, s.reception_monotonic_ns);
      if (s.topic == "lamina/robot/state") {
        if (auto j = recorder::sample_json("lamina::RobotState", s.cdr))
          last_seq = (*j)["header"]["seq"].get<std::uint64_t>();
      }
      return true;
    });
    loss_ms.push_back(static_cast<double>(kill_ns - last_rx) * 1e-6);
    lost_states.push_back(static_cast<double>(seq_at_kill > last_seq ? seq_at_kill - last_seq : 0));
    err << "bench recorder: trial " << t + 1 << "/" << o.trials << ": " << loss_ms.back()
        << " ms lost\n";
  }
  host.stop_all();

  print(
      out,
      "bench recorder: lamina record (own process) under 500 Hz RobotState + 2 x 60 Hz ToolPose + "
      "heartbeats, %.0f s window\n",
      wall);
  print(
      out,
      "  CPU share: recorder %.1f %% of one core; publisher (this process, the baseline) %.1f %%; "
      "ratio %.2f\n",
      rec_cpu * 100, pub_cpu * 100, pub_cpu > 0 ? rec_cpu / pub_cpu : 0.0);
  print(out,
        "  recorded %llu samples in %.1f s (%.0f /s), payload %.2f MiB/min, file %.2f MiB/min\n",
        static_cast<unsigned long long>(samples), recorded_s,
        static_cast<double>(samples) / std::max(1e-9, recorded_s),
        static_cast<double>(payload) / std::max(1e-9, recorded_s) * 60 / 1048576.0,
        file_bytes / std::max(1e-9, recorded_s) * 60 / 1048576.0);
  print(
      out,
      "  kill -9 over %d trials: loss (kill - last recorded sample) p50 %.1f ms, p90 %.1f ms, max "
      "%.1f ms; RobotState samples "
      "lost p50 %.0f, max %.0f (500 Hz: 50 = 100 ms)\n",
      o.trials, core::percentile(loss_ms, 0.5), core::percentile(loss_ms, 0.9),
      core::percentile(loss_ms, 1.0), core::percentile(lost_states, 0.5),
      core::percentile(lost_states, 1.0));
  std::filesystem::remove_all(dir);
  return 0;
}

}  // namespace lamina::bench
