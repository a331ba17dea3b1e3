// `lamina bench ur5`: (1) an idle sleep loop at the e-Series period as the machine's baseline,
// (2) the UR5 simulator streaming at 500 Hz (or 125 Hz for --version 3.x) to the ur5_adapter
// component hosted on DDS with a RobotState reader, in the same run. Prints the simulator's
// period jitter (p50/p99/p99.9/max, with the VM stalls over 5 ms counted separately) next to the
// idle loop's, and the adapter's receive -> decode -> publish latency percentiles.
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include <nlohmann/json.hpp>

#include "lamina/bench/ur5.hpp"
#include "bench.hpp"
#include "lamina/verbs/common.hpp"
#include "lamina/core/host.hpp"
#include "lamina/core/percentile.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/ur5/comm/tcp.hpp"
#include "lamina/urscript/urscript.hpp"
#include "lamina/ur5/ur5_adapter_component.hpp"
#include "robotPubSubTypes.h"
#include "ur5_simulator.hpp"

namespace lamina::bench {

namespace {

struct JitterStats {
  std::size_t count = 0;
  std::size_t stalls_over_5ms = 0;
  double p50_us = 0, p99_us = 0, p999_us = 0, max_us = 0;  // |period - nominal|
  double p99_us_without_stalls = 0;
  double mean_period_us = 0;
};

JitterStats jitter(const std::vector<std::int64_t>& periods_ns, double nominal_s) {
  JitterStats s;
  s.count = periods_ns.size();
  if (periods_ns.empty()) return s;
  std::vector<double> dev, dev_no_stall;
  double sum = 0;
  for (std::int64_t p : periods_ns) {
    const double d = std::abs(static_cast<double>(p) * 1e-3 - nominal_s * 1e6);
    dev.push_back(d);
    sum += static_cast<double>(p) * 1e-3;
    if (p > 5000000) {
      ++s.stalls_over_5ms;
    } else {
      dev_no_stall.push_back(d);
    }
  }
  auto pct = [](const std::vector<double>& v, double q) {
    return v.empty() ? 0.0 : core::percentile(v, q);
  };
  s.p50_us = pct(dev, 0.5);
  s.p99_us = pct(dev, 0.99);
  s.p999_us = pct(dev, 0.999);
  s.max_us = pct(dev, 1.0);
  s.p99_us_without_stalls = pct(dev_no_stall, 0.99);
  s.mean_period_us = sum / static_cast<double>(periods_ns.size());
  return s;
}

std::vector<std::int64_t> idle_sleep_loop(double period_s, double duration_s) {
  const auto period_ns = static_cast<std::int64_t>(std::llround(period_s * 1e9));
  std::vector<std::int64_t> out;
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  std::int64_t last = 0;
  const auto n = static_cast<std::size_t>(duration_s / period_s);
  while (out.size() < n) {
    next.tv_nsec += period_ns;
    while (next.tv_nsec >= 1000000000) {
      next.tv_nsec -= 1000000000;
      ++next.tv_sec;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    const std::int64_t t = static_cast<std::int64_t>(now.tv_sec) * 1000000000 + now.tv_nsec;
    if (last != 0) out.push_back(t - last);
    last = t;
    // Same grid restart as the simulator after a long stall.
    const std::int64_t next_ns = static_cast<std::int64_t>(next.tv_sec) * 1000000000 + next.tv_nsec;
    if (t - next_ns > 4 * period_ns) next = now;
  }
  return out;
}

// Reads RobotState like a safety monitor would, counting samples.
class StateCounter : public core::Component {
 public:
  explicit StateCounter(core::ComponentContext ctx) : Component(std::move(ctx)) {
    declare_input<lamina::RobotStatePubSubType>(
        params().require<std::string>("topic"), "telemetry",
        [this](const lamina::RobotState& s, const core::SampleMeta&) {
          if (s.connected()) ++count;
        });
  }
  std::atomic<std::uint64_t> count{0};
};

// A program that keeps the burr in the phantom's left hemilamina for about `grind_s`: a fast
// approach from home, then passes along the lamina at 5 mm/s, each 0.5 mm deeper than the last
// (so every pass cuts fresh bone), alternating direction. T_robot_image is the simulator's default.
std::string grinding_program(const imaging::PhantomModel& phantom, double grind_s) {
  const Eigen::Vector3d origin_in_robot_mm =
      sim::ur5::default_T_robot_image_mm().topRightCorner<3, 1>();
  auto robot_mm = [&](double x_anat, double y_anat, double height_mm) {
    const double z = phantom.upper_surface_z(x_anat, y_anat) + height_mm;
    return Eigen::Vector3d(phantom.anat_to_image(Eigen::Vector3d(x_anat, y_anat, z)) +
                           origin_in_robot_mm);
  };
  std::vector<urscript::ScriptWaypoint> w;
  auto add = [&](const Eigen::Vector3d& p, double speed) {
    urscript::ScriptWaypoint s;
    s.tip_robot_mm = p;
    s.speed_mm_s = speed;
    w.push_back(s);
  };
  const double x = 8.0, y_lo = -6.0, y_hi = 6.0, speed = 5.0;
  add(robot_mm(x, y_lo, 40.0), 250.0);
  add(robot_mm(x, y_lo, 2.0), 30.0);
  const int passes = 1 + static_cast<int>(std::ceil(grind_s * speed / (y_hi - y_lo)));
  for (int n = 0; n < passes; ++n) {
    const double depth = std::min(3.0, 0.5 * (n + 1));
    const double y_from = n % 2 == 0 ? y_lo : y_hi, y_to = n % 2 == 0 ? y_hi : y_lo;
    add(robot_mm(x, y_from, -depth), speed);
    add(robot_mm(x, y_to, -depth), speed);
  }
  urscript::ProgramOptions o;
  o.name = "bench_grind";
  o.tool_rotvec_rad = urscript::tool_rotvec_pointing_down(phantom.up_direction_image());
  o.acceleration_m_s2 = 1.0;
  return urscript::generate_program(w, o);
}

// Percentiles of plain durations (us), for the tick's lateness and work.
struct Percentiles {
  double p50_us = 0, p99_us = 0, max_us = 0;
};
Percentiles percentiles(std::vector<std::int64_t> ns) {
  Percentiles p;
  if (ns.empty()) return p;
  p.p50_us = core::percentile(ns, 0.5) * 1e-3;
  p.p99_us = core::percentile(ns, 0.99) * 1e-3;
  p.max_us = core::percentile(ns, 1.0) * 1e-3;
  return p;
}

void print_stats(std::ostream& out, const char* name, const JitterStats& s) {
  print(out,
        "  %-22s n=%zu mean period %.1f us | |period-nominal| p50 %.1f us, p99 %.1f us, p99.9 %.1f "
        "us, max %.1f us"
        " | stalls >5 ms: %zu | p99 without stalls %.1f us\n",
        name, s.count, s.mean_period_us, s.p50_us, s.p99_us, s.p999_us, s.max_us, s.stalls_over_5ms,
        s.p99_us_without_stalls);
}

int run_bench(const Ur5BenchOptions& o, std::ostream& out, std::ostream& err) {
  sim::ur5::SimOptions so;
  so.version = o.version;
  so.rt_port = so.secondary_port = so.dashboard_port = so.rtde_port = 0;
  so.start_running = true;
  so.record_periods = true;
  so.realtime_priority = o.realtime_priority;
  so.spin_us = o.spin_us;
  std::unique_ptr<imaging::PhantomModel> phantom;
  if (o.grind) {
    imaging::PhantomOptions po;
    po.spacing_mm = Eigen::Vector3d::Constant(0.5);  // as `lamina sim ur5 --phantom`
    phantom = std::make_unique<imaging::PhantomModel>(po);
    so.volume = std::make_shared<imaging::Volume>(imaging::generate_phantom(*phantom));
    so.protective_stop_force_n = 0;  // keep grinding for the whole phase, whatever the force
  }
  const double period = ur5::rt::parse_version(o.version).period_s();

  print(out, "lamina bench ur5: %.1f s per phase, controller %s (%.0f Hz), %u CPUs\n", o.duration_s,
        o.version.c_str(), 1.0 / period, std::thread::hardware_concurrency());
  bool memory_locked = false;
  std::string mlock_why = "not requested";
  if (o.realtime_priority > 0) memory_locked = sim::ur5::lock_process_memory(&mlock_why);
  print(out, "scheduling: %s; mlockall: %s; simulator spin before deadline: %d us\n",
        o.realtime_priority > 0 ? "SCHED_FIFO requested (idle loop and simulator tick thread)"
                                : "SCHED_OTHER",
        memory_locked ? "yes" : mlock_why.c_str(), o.spin_us);
  print(out, "phase 1: idle clock_nanosleep loop at %.1f ms (baseline)\n", period * 1e3);
  std::vector<std::int64_t> idle_periods;
  bool idle_fifo = false;
  std::thread idle_thread([&] {
    if (o.realtime_priority > 0) idle_fifo = sim::ur5::set_realtime_priority(o.realtime_priority);
    idle_periods = idle_sleep_loop(period, o.duration_s);
  });
  idle_thread.join();
  const auto idle = jitter(idle_periods, period);
  if (o.realtime_priority > 0 && !idle_fifo)
    print(out, "  SCHED_FIFO not permitted for the idle loop: normal scheduling\n");

  print(out, "phase 2: simulator -> ur5_adapter -> DDS RobotState reader%s\n",
        o.grind ? ", the simulator grinding the phantom (program on 30002)" : "");
  sim::ur5::Ur5Simulator simulator(so);
  simulator.start();
  if (o.realtime_priority > 0 && !simulator.realtime().fifo) {
    print(out, "  SCHED_FIFO not permitted for the simulator's tick thread: normal scheduling\n");
  }
  const int domain = verbs::resolve_domain(o.domain) > 0 ? verbs::resolve_domain(o.domain)
                                                         : 1 + static_cast<int>(getpid() % 200);
  const std::string timing = (std::filesystem::temp_directory_path() /
                              ("lamina_bench_ur5_" + std::to_string(getpid()) + ".json"))
                                 .string();
  const std::string prefix = "lamina/bench/ur5_" + std::to_string(getpid());
  core::ComponentRegistry registry;
  ur5::register_components(registry);
  registry.add<StateCounter>("state_counter", "");
  core::HostOptions ho;
  ho.domain_id = domain;
  ho.participant_name = "bench_ur5";
  ho.heartbeats = false;
  std::uint64_t received = 0;
  {
    core::Host host(ho);
    host.add(registry,
             core::ComponentSpec{"robot", "ur5_adapter",
                                 core::make_params({{"topic_prefix", prefix},
                                                    {"interface", "realtime"},
                                                    {"rt_port", simulator.rt_port()},
                                                    {"dashboard_port", simulator.dashboard_port()},
                                                    {"version", o.version},
                                                    {"timing_out", timing}})});
    auto& counter = dynamic_cast<StateCounter&>(host.add(
        registry, core::ComponentSpec{"reader", "state_counter",
                                      core::make_params({{"topic", prefix + "/robot/state"}})}));
    host.configure_all();
    host.start_all();
    if (phantom) {
      auto script = ur5::comm::TcpConnection::connect("127.0.0.1", simulator.secondary_port(),
                                                      std::chrono::milliseconds(1000));
      if (!script.send_all(grinding_program(*phantom, o.duration_s) + "\n",
                           std::chrono::milliseconds(1000))) {
        print(err, "error: could not send the grinding program\n");
        return 1;
      }
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(o.duration_s));
    host.stop_all();
    received = counter.count.load();
  }
  const auto snap = simulator.snapshot();
  const auto ticks = simulator.tick_timing();
  const auto sim_stats = jitter(ticks.periods_ns, period);
  simulator.stop();
  nlohmann::json lat;
  std::ifstream(timing) >> lat;
  std::filesystem::remove(timing);

  print(out, "results:\n");
  print_stats(out, "idle sleep loop", idle);
  print_stats(out, "simulator ticks", sim_stats);
  const auto late = percentiles(ticks.late_ns), work = percentiles(ticks.work_ns);
  print(out,
        "  simulator tick: wake-up after deadline p50 %.1f us, p99 %.1f us, max %.1f us | work per "
        "tick"
        " (lock, step, encode, send) p50 %.1f us, p99 %.1f us, max %.1f us\n",
        late.p50_us, late.p99_us, late.max_us, work.p50_us, work.p99_us, work.max_us);
  print(out, "  ratios sim/idle: p99 %.2f, p99 without stalls %.2f, stalls %zu vs %zu\n",
        idle.p99_us > 0 ? sim_stats.p99_us / idle.p99_us : 0.0,
        idle.p99_us_without_stalls > 0
            ? sim_stats.p99_us_without_stalls / idle.p99_us_without_stalls
            : 0.0,
        sim_stats.stalls_over_5ms, idle.stalls_over_5ms);
  auto print_lat = [&out](const char* name, const nlohmann::json& j) {
    print(out, "  adapter %-30s n=%llu p50 %.1f us, p99 %.1f us, p99.9 %.1f us, max %.1f us\n",
          name, static_cast<unsigned long long>(j.value("count", 0)), j.value("p50_ns", 0) / 1e3,
          j.value("p99_ns", 0) / 1e3, j.value("p999_ns", 0) / 1e3, j.value("max_ns", 0) / 1e3);
  };
  print_lat("decode + convert + publish:", lat["decode_publish"]);
  print_lat("receive -> published (+hand-off):", lat["receive_to_published"]);
  if (o.grind) {
    print(out,
          "  grinding: %llu voxels removed, %.1f mg, program %s at the end, %llu cycles merged "
          "(queue full)\n",
          static_cast<unsigned long long>(snap.removed_voxels), snap.removed_mass_mg,
          snap.program_running ? "still running" : "ended",
          static_cast<unsigned long long>(snap.grinding_overruns));
  }
  print(out, "  packets sent %llu, states read by the DDS reader %llu, bad packets %llu\n",
        static_cast<unsigned long long>(snap.packets_sent),
        static_cast<unsigned long long>(received),
        static_cast<unsigned long long>(lat.value("bad_packets", 0)));
  const double lat_p99 = lat["decode_publish"].value("p99_ns", 0) / 1e3;
  const bool jitter_ok = sim_stats.p99_us_without_stalls < 500.0;
  const bool latency_ok = lat_p99 < 100.0;
  print(out,
        "targets: simulator p99 jitter (stalls counted separately) < 500 us: %s; adapter p99 < 100 "
        "us: %s\n",
        jitter_ok ? "met" : "MISSED", latency_ok ? "met" : "MISSED");
  return 0;
}

}  // namespace

int run_bench_ur5(const Ur5BenchOptions& o, std::ostream& out, std::ostream& err) {
  return run_bench(o, out, err);
}

}  // namespace lamina::bench
