// The safety_monitor component on real Fast DDS (loopback, pid-derived domain, test-named
// topics): a bad RobotState produces a StopCommand and a SafetyEvent; a re-arm is refused while
// the condition lasts; with two monitors of different ownership strengths in two processes the
// strong one speaks alone, and after a kill -9 of it the weak one's stop still arrives.
// The strong monitor's process is this same executable started with --safety-monitor-child.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <thread>

#include "lamina/core/clock.hpp"
#include "lamina/core/host.hpp"
#include "lamina/core/logging.hpp"
#include "lamina/safety_monitor/safety_monitor_component.hpp"
#include "lamina/urscript/urscript.hpp"
#include "imagingPubSubTypes.h"
#include "planningPubSubTypes.h"
#include "process.hpp"
#include "registrationPubSubTypes.h"
#include "robotPubSubTypes.h"
#include "safetyPubSubTypes.h"
#include "test_components.hpp"

using namespace std::chrono_literals;
using lamina::core::ComponentSpec;
using lamina::core::Host;
using lamina::testing::Collector;

namespace {

// What a UR5 adapter, a planner, the registration and an operator console would publish.
class World : public lamina::core::Component {
 public:
  explicit World(lamina::core::ComponentContext ctx) : Component(std::move(ctx)) {
    const auto prefix = params().require<std::string>("topic_prefix");
    lamina::core::QosOverrides state_qos;
    state_qos.deadline = 6ms;  // what the adapter offers at 500 Hz
    state = &declare_output<lamina::RobotStatePubSubType>(prefix + "/robot/state", "telemetry",
                                                          state_qos);
    path = &declare_output<lamina::GrindingPathPubSubType>(prefix + "/planner/path", "latched");
    pairs = &declare_output<lamina::SurfacePairsPubSubType>(prefix + "/sampler/pairs", "latched");
    registration =
        &declare_output<lamina::RegistrationPubSubType>(prefix + "/registration/result", "latched");
    program =
        &declare_output<lamina::MotionProgramPubSubType>(prefix + "/robot/program", "command");
    command =
        &declare_output<lamina::OperatorCommandPubSubType>(prefix + "/operator/command", "command");
  }
  lamina::core::Output<lamina::RobotState>* state = nullptr;
  lamina::core::Output<lamina::GrindingPath>* path = nullptr;
  lamina::core::Output<lamina::SurfacePairs>* pairs = nullptr;
  lamina::core::Output<lamina::Registration>* registration = nullptr;
  lamina::core::Output<lamina::MotionProgram>* program = nullptr;
  lamina::core::Output<lamina::OperatorCommand>* command = nullptr;
};

YAML::Node monitor_params(const std::string& prefix, int strength) {
  return lamina::core::make_params({{"topic_prefix", prefix},
                                    {"ownership_strength", strength},
                                    {"state_timeout_periods", 25.0},
                                    // 50 ms: VM stalls of 5-20 ms must not trip these tests
                                    {"state_deadline_ms", 50.0},
                                    // as bench.yaml ships it: no plan active unchecked
                                    {"require_derived_floor", true}});
}

lamina::core::HostOptions host_options(int domain, const std::string& name) {
  lamina::core::HostOptions ho;
  ho.domain_id = domain;
  ho.participant_name = name;
  ho.heartbeats = false;
  return ho;
}

struct Fixture {
  lamina::core::ComponentRegistry registry;
  std::unique_ptr<Host> host;
  World* world = nullptr;
  Collector<lamina::StopCommandPubSubType>* stops = nullptr;
  Collector<lamina::SafetyEventPubSubType>* events = nullptr;
  Collector<lamina::SafetyStatusPubSubType>* statuses = nullptr;
  std::string prefix;
  int domain = 0;
  std::atomic<bool> pumping{false};
  std::atomic<bool> bad{false};
  std::atomic<std::int64_t> bad_sent_ns{0};
  std::thread pump;
  int seq = 0;

  // with_monitor: a monitor named "weak" (strength 50) in this process, or "monitor" (100).
  explicit Fixture(const std::string& salt, const std::string& monitor_name, int strength) {
    domain = lamina::testing::test_domain(salt);
    prefix = "lamina/test/safety_" + salt + "_" + std::to_string(domain);
    lamina::safety_monitor::register_components(registry);
    registry.add<World>("world", "");
    registry.add<Collector<lamina::StopCommandPubSubType>>("stop_collector", "");
    registry.add<Collector<lamina::SafetyEventPubSubType>>("event_collector", "");
    registry.add<Collector<lamina::SafetyStatusPubSubType>>("status_collector", "");
    host = std::make_unique<Host>(host_options(domain, "safety_test"));
    if (!monitor_name.empty()) {
      host->add(registry,
                ComponentSpec{monitor_name, "safety_monitor", monitor_params(prefix, strength)});
    }
    world = dynamic_cast<World*>(&host->add(
        registry,
        ComponentSpec{"world", "world", lamina::core::make_params({{"topic_prefix", prefix}})}));
    stops = dynamic_cast<Collector<lamina::StopCommandPubSubType>*>(&host->add(
        registry, ComponentSpec{"stops", "stop_collector",
                                lamina::core::make_params(
                                    {{"topic", prefix + "/safety/stop"}, {"profile", "safety"}})}));
    events = dynamic_cast<Collector<lamina::SafetyEventPubSubType>*>(&host->add(
        registry, ComponentSpec{"events", "event_collector",
                                lamina::core::make_params({{"topic", prefix + "/safety/event"},
                                                           {"profile", "safety"}})}));
    statuses = dynamic_cast<Collector<lamina::SafetyStatusPubSubType>*>(&host->add(
        registry, ComponentSpec{"statuses", "status_collector",
                                lamina::core::make_params({{"topic", prefix + "/safety/status"},
                                                           {"profile", "heartbeat"}})}));
    host->configure_all();
    host->start_all();
  }
  ~Fixture() {
    pumping = false;
    if (pump.joinable()) pump.join();
    host->stop_all();
  }

  // RobotState at 500 Hz on a 2 ms grid from its own thread; NaN in y while `bad`.
  void start_pump() {
    pumping = true;
    pump = std::thread([this] {
      auto next = std::chrono::steady_clock::now();
      double t = 0;
      while (pumping) {
        next += 2ms;
        std::this_thread::sleep_until(next);
        lamina::RobotState s;
        s.controller_time_s(t += 0.002);
        s.tcp_position_m()[0] = 0.41;
        s.tcp_position_m()[1] = 0.0;
        s.tcp_position_m()[2] = 0.3;
        s.robot_mode(7);
        s.safety_mode(1);
        s.connected(true);
        const bool b = bad.load();
        if (b) s.tcp_position_m()[1] = std::numeric_limits<double>::quiet_NaN();
        if (b && bad_sent_ns == 0) bad_sent_ns = lamina::core::monotonic_ns();
        world->state->publish(s);
      }
    });
  }

  void publish_plan_and_registration() {
    lamina::Registration r;
    r.registration_id("reg-1");
    r.valid(true);
    for (std::size_t i = 0; i < 16; i += 5) {
      r.T_robot_image().m()[i] = 1.0;
      r.T_robot_tracker().m()[i] = 1.0;
      r.T_tracker_image().m()[i] = 1.0;
    }
    world->registration->publish(r);
    // The box as sampled: lights 2 mm apart under the path, the lower surface 1 mm below it.
    lamina::SurfacePairs pairs;
    pairs.box_id("box-1");
    pairs.rows(3);
    pairs.cols(11);
    for (std::uint32_t row = 0; row < 3; ++row) {
      for (std::uint32_t col = 0; col < 11; ++col) {
        lamina::SurfacePair pair;
        pair.row(row);
        pair.col(col);
        pair.upper_hit(true);
        pair.lower_hit(true);
        pair.lower_mm().x(400.0 + 2.0 * col);
        pair.lower_mm().y(-2.0 + 2.0 * row);
        pair.lower_mm().z(299.0);
        pairs.pairs().push_back(pair);
      }
    }
    world->pairs->publish(pairs);
    lamina::GrindingPath p;
    p.box_id("box-1");
    p.plan_hash("plan-1");
    p.registration_id("reg-1");
    p.verified(true);
    p.up_direction_robot().z(1.0);
    p.v_max_mm_s(10.0);
    for (int i = 0; i <= 10; ++i) {
      lamina::Waypoint w;
      w.tip_robot_mm().x(400.0 + 2.0 * i);
      w.tip_robot_mm().z(300.0);
      w.floor_clearance_mm(1.0);
      w.speed_mm_s(5.0);
      p.waypoints().push_back(w);
    }
    world->path->publish(p);
    path = p;
  }
  lamina::GrindingPath path;  // the plan published by publish_plan_and_registration

  // The latest SafetyStatus of `monitor` received after sample index `from`, if any.
  std::optional<lamina::SafetyStatus> status_of(const std::string& monitor, std::size_t from = 0) {
    std::lock_guard<std::mutex> lock(statuses->mutex());
    return status_of_locked(monitor, from);
  }
  // The same, for wait_until predicates (which run with the collector's mutex held).
  std::optional<lamina::SafetyStatus> status_of_locked(const std::string& monitor,
                                                       std::size_t from) const {
    for (std::size_t i = statuses->samples.size(); i-- > from;) {
      if (statuses->samples[i].monitor_name().to_string() == monitor) return statuses->samples[i];
    }
    return std::nullopt;
  }
  std::size_t status_count() {
    std::lock_guard<std::mutex> lock(statuses->mutex());
    return statuses->samples.size();
  }

  void rearm() {
    lamina::OperatorCommand c;
    c.command_id("rearm-" + std::to_string(++seq));
    c.action(lamina::OPERATOR_REARM);
    c.operator_id("surgeon");
    world->command->publish(c);
  }

  // Re-arms until `count` monitors reported armed (each rearm is answered by every monitor).
  bool arm(std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      std::size_t before = 0;
      {
        std::lock_guard<std::mutex> lock(events->mutex());
        before = events->samples.size();
      }
      rearm();
      std::set<std::string> armed_sources;
      events->wait_until(
          [&] {
            armed_sources.clear();
            for (std::size_t i = before; i < events->samples.size(); ++i) {
              const auto& e = events->samples[i];
              if (e.rule().to_string() == "operator_rearm" && e.armed())
                armed_sources.insert(e.header().source().to_string());
            }
            return armed_sources.size() >= 1;
          },
          500ms);
      // Exclusive ownership: the collector hears only the strongest monitor's events, so a
      // second monitor's armed state cannot be seen here.
      if (!armed_sources.empty()) return true;
    }
    return false;
  }

  bool wait_matched(std::size_t monitors) {
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (std::chrono::steady_clock::now() < until) {
      if (world->state->matched_readers() >= static_cast<int>(monitors) &&
          world->command->matched_readers() >= static_cast<int>(monitors) &&
          world->path->matched_readers() >= static_cast<int>(monitors) &&
          stops->matched_writers >= static_cast<int>(monitors))
        return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  }

  std::size_t stop_count() {
    std::lock_guard<std::mutex> lock(stops->mutex());
    return stops->samples.size();
  }
};

}  // namespace

TEST(SafetyMonitorDds, BadRobotStateProducesAStopCommandAndASafetyEvent) {
  Fixture f("bad_state", "monitor", 100);
  ASSERT_TRUE(f.wait_matched(1));
  f.publish_plan_and_registration();
  f.start_pump();
  ASSERT_TRUE(f.arm(10s)) << "the monitor never armed";
  std::this_thread::sleep_for(100ms);
  {
    std::lock_guard<std::mutex> lock(f.stops->mutex());
    ASSERT_FALSE(f.stops->samples.empty()) << "a monitor starts not armed and says so with a stop";
    for (const auto& s : f.stops->samples) {
      ASSERT_EQ(s.rule().to_string(), "startup_not_armed") << "a stop while everything is fine";
    }
  }

  const std::size_t before = f.stop_count();  // the startup stop
  f.bad = true;
  ASSERT_TRUE(f.stops->wait_until([&] { return f.stops->samples.size() > before; }, 3s))
      << "no StopCommand after a NaN RobotState";
  const auto arrived_ns = lamina::core::monotonic_ns();
  {
    std::lock_guard<std::mutex> lock(f.stops->mutex());
    const auto& s = f.stops->samples[before];
    EXPECT_EQ(s.channel().to_string(), "monitor");
    EXPECT_EQ(s.rule().to_string(), "R5_bad_input");
    EXPECT_EQ(s.kind(), lamina::STOP_MOTION);
    EXPECT_NE(s.reason().to_string().find("non-finite"), std::string::npos)
        << s.reason().to_string();
  }
  std::printf("NaN RobotState written -> StopCommand received: %.3f ms\n",
              static_cast<double>(arrived_ns - f.bad_sent_ns) * 1e-6);
  ASSERT_TRUE(f.events->wait_until(
      [&] {
        for (const auto& e : f.events->samples) {
          if (e.rule().to_string() == "R5_bad_input" && e.severity() == lamina::SAFETY_STOP &&
              !e.armed())
            return true;
        }
        return false;
      },
      2s));

  // While the NaN keeps coming the state is not usable: a re-arm is refused, and stays so.
  f.rearm();
  ASSERT_TRUE(f.events->wait_until(
      [&] {
        return f.events->samples.back().rule().to_string() == "operator_rearm" &&
               !f.events->samples.back().armed();
      },
      2s));
  EXPECT_NE(f.events->samples.back().message().to_string().find("refused"), std::string::npos);
  // The monitor's own status says so too, with the reason, for a console to show.
  const std::size_t status_mark = f.status_count();
  ASSERT_TRUE(f.statuses->wait_until([&] { return f.statuses->samples.size() > status_mark; }, 2s))
      << "no SafetyStatus at 5 Hz";
  {
    const auto st = f.status_of("monitor", status_mark);
    ASSERT_TRUE(st.has_value());
    EXPECT_FALSE(st->armed());
    EXPECT_EQ(st->ownership_strength(), 100);
    EXPECT_FALSE(st->reason().to_string().empty()) << "a status that is not armed says why";
    EXPECT_FALSE(st->active_plan_hash().to_string().empty()) << "the verified plan is active";
  }
  // The condition gone, the operator re-arms.
  f.bad = false;
  EXPECT_TRUE(f.arm(5s));
  const std::size_t armed_mark = f.status_count();
  ASSERT_TRUE(f.statuses->wait_until([&] { return f.statuses->samples.size() > armed_mark; }, 2s));
  const auto st = f.status_of("monitor", armed_mark);
  ASSERT_TRUE(st.has_value());
  EXPECT_TRUE(st->armed());
  EXPECT_TRUE(st->reason().to_string().empty());
}

TEST(SafetyMonitorDds, ForgedProgramHashIsStopped) {
  Fixture f("forged", "monitor", 100);
  ASSERT_TRUE(f.wait_matched(1));
  f.publish_plan_and_registration();
  f.start_pump();
  ASSERT_TRUE(f.arm(10s));
  lamina::MotionProgram p;
  p.program_id("prog-forged");
  p.plan_hash("not-the-plan");
  p.script("def x():\nend\n");
  f.world->program->publish(p);
  ASSERT_TRUE(f.stops->wait_until(
      [&] {
        return !f.stops->samples.empty() &&
               f.stops->samples.back().rule().to_string() == "R6_program_not_verified_plan";
      },
      3s));
}

// The plan's own hash on a script that goes half a millimetre deeper at one waypoint: the
// monitor decodes the script, finds the move that is not the plan's and stops, naming it, as
// soon as the program arrives (before any EXECUTE). The genuine script passes the same check.
TEST(SafetyMonitorDds, AScriptAlteredUnderThePlansHashIsStoppedOnArrival) {
  Fixture f("tampered", "monitor", 100);
  ASSERT_TRUE(f.wait_matched(1));
  f.publish_plan_and_registration();
  f.start_pump();
  ASSERT_TRUE(f.arm(10s));
  const auto script = [&](double dz_at_3_mm) {
    std::vector<lamina::urscript::ScriptWaypoint> w;
    for (const auto& p : f.path.waypoints()) {
      w.push_back(
          {Eigen::Vector3d(p.tip_robot_mm().x(), p.tip_robot_mm().y(), p.tip_robot_mm().z()),
           p.speed_mm_s(), 0.0});
    }
    w[3].tip_robot_mm.z() += dz_at_3_mm;
    lamina::urscript::ProgramOptions o;
    o.tool_rotvec_rad = lamina::urscript::tool_rotvec_pointing_down(Eigen::Vector3d::UnitZ());
    return lamina::urscript::generate_program(w, o);
  };
  lamina::MotionProgram genuine;
  genuine.program_id("prog-genuine");
  genuine.plan_hash("plan-1");
  genuine.script(script(0.0));
  f.world->program->publish(genuine);
  std::this_thread::sleep_for(500ms);
  {
    std::lock_guard<std::mutex> lock(f.stops->mutex());
    for (const auto& s : f.stops->samples)
      EXPECT_NE(s.rule().to_string().rfind("R6_", 0), 0u) << "the genuine program was stopped";
  }
  lamina::MotionProgram tampered = genuine;
  tampered.program_id("prog-tampered");
  tampered.script(script(-0.5));
  f.world->program->publish(tampered);
  ASSERT_TRUE(f.stops->wait_until(
      [&] {
        return !f.stops->samples.empty() &&
               f.stops->samples.back().rule().to_string() == "R6_program_differs_from_plan";
      },
      3s));
  EXPECT_NE(f.stops->samples.back().reason().to_string().find("move 3 goes to"), std::string::npos)
      << f.stops->samples.back().reason().to_string();
}

// A path whose verified flag lies (a waypoint 1 mm under the floor the monitor derives from the
// sampled pairs, its own floor clearance claiming 1 mm): stopped on arrival, never active, so
// its program is refused too.
TEST(SafetyMonitorDds, APathWhoseVerifiedFlagLiesIsStoppedAndNeverActive) {
  Fixture f("lying", "monitor", 100);
  ASSERT_TRUE(f.wait_matched(1));
  f.publish_plan_and_registration();
  f.start_pump();
  ASSERT_TRUE(f.arm(10s)) << "the genuine plan, checked against its pairs, is armed";
  auto lying = f.path;
  lying.plan_hash("plan-lying");
  lying.waypoints()[5].tip_robot_mm().z(298.0);
  f.world->path->publish(lying);
  ASSERT_TRUE(f.stops->wait_until(
      [&] {
        return !f.stops->samples.empty() &&
               f.stops->samples.back().rule().to_string() == "R6_path_below_derived_floor";
      },
      3s));
  EXPECT_NE(f.stops->samples.back().reason().to_string().find("waypoint 5"), std::string::npos)
      << f.stops->samples.back().reason().to_string();
  const std::size_t mark = f.status_count();
  ASSERT_TRUE(f.statuses->wait_until([&] { return f.statuses->samples.size() > mark; }, 2s));
  const auto st = f.status_of("monitor", mark);
  ASSERT_TRUE(st.has_value());
  EXPECT_TRUE(st->active_plan_hash().to_string().empty()) << "the lying path became active";
}

// The strong monitor (strength 100) runs in a child process; the weak one (50) here.
TEST(SafetyMonitorDds, WeakMonitorsStopArrivesAfterTheStrongOneIsKilled) {
  Fixture f("failover", "weak", 50);
  const std::string exe = lamina::core::self_executable();
  const std::string log = lamina::testing::temp_dir("safety_failover") + "/strong.log";
  lamina::testing::ChildProcess strong(
      {exe, "--safety-monitor-child", std::to_string(f.domain), f.prefix}, log);
  ASSERT_TRUE(f.wait_matched(2)) << lamina::testing::read_file(log);
  f.publish_plan_and_registration();
  f.start_pump();
  ASSERT_TRUE(f.arm(10s)) << lamina::testing::read_file(log);
  std::this_thread::sleep_for(300ms);
  f.rearm();  // the weak one too, in case its first answer was shadowed
  std::this_thread::sleep_for(300ms);

  // The weak monitor's events are shadowed by the strong one's; its status is not: each
  // monitor reports under its own name (this is how `lamina operator rearm` sees them all).
  {
    const std::size_t mark = f.status_count();
    ASSERT_TRUE(f.statuses->wait_until(
        [&] { return f.status_of_locked("weak", mark) && f.status_of_locked("monitor", mark); },
        3s))
        << "a monitor's SafetyStatus is missing";
    EXPECT_EQ(f.status_of("weak", mark)->ownership_strength(), 50);
    EXPECT_EQ(f.status_of("monitor", mark)->ownership_strength(), 100);
  }

  // Both alive: only the strong monitor's stop is delivered (exclusive ownership).
  const std::size_t before_trip = f.stop_count();
  f.bad = true;
  ASSERT_TRUE(f.stops->wait_until([&] { return f.stops->samples.size() > before_trip; }, 3s));
  std::this_thread::sleep_for(300ms);
  {
    std::lock_guard<std::mutex> lock(f.stops->mutex());
    for (std::size_t i = before_trip; i < f.stops->samples.size(); ++i) {
      const auto id = f.stops->samples[i].command_id().to_string();
      EXPECT_EQ(id.rfind("monitor-", 0), 0u)
          << id << ": the weak monitor spoke while the strong one was alive";
    }
  }
  f.bad = false;
  f.bad_sent_ns = 0;
  std::this_thread::sleep_for(200ms);
  ASSERT_TRUE(f.arm(5s));
  std::this_thread::sleep_for(200ms);
  f.rearm();
  std::this_thread::sleep_for(600ms);  // past the stop repeats of the first trip
  const std::size_t before = f.stop_count();

  // kill -9 the strong one and at once send the bad state: its liveliness has not lapsed yet,
  // so the weak one's first stop is shadowed; a repeat after the 250 ms lease lands.
  strong.kill_hard();
  const auto killed_ns = lamina::core::monotonic_ns();
  f.bad = true;
  ASSERT_TRUE(f.stops->wait_until(
      [&] {
        for (std::size_t i = before; i < f.stops->samples.size(); ++i) {
          if (f.stops->samples[i].command_id().to_string().rfind("weak-", 0) == 0) return true;
        }
        return false;
      },
      3s))
      << "the weak monitor's stop never arrived after the strong one died";
  std::printf("strong monitor killed -> weak monitor's StopCommand received: %.1f ms\n",
              static_cast<double>(lamina::core::monotonic_ns() - killed_ns) * 1e-6);
}

// The child: one host with the strong monitor until killed.
int run_strong_monitor(int domain, const std::string& prefix, const std::string& params_yaml) {
  lamina::core::ComponentRegistry registry;
  lamina::safety_monitor::register_components(registry);
  Host host(host_options(domain, "safety_test_strong"));
  host.add(registry, ComponentSpec{"monitor", "safety_monitor",
                                   params_yaml.empty() ? monitor_params(prefix, 100)
                                                       : YAML::Load(params_yaml)});
  host.configure_all();
  host.start_all();
  host.wait_for_shutdown(60s);
  host.stop_all();
  return 0;
}

int main(int argc, char** argv) {
  if (argc >= 4 && std::string(argv[1]) == "--safety-monitor-child") {
    return run_strong_monitor(std::atoi(argv[2]), argv[3], argc >= 5 ? argv[4] : "");
  }
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
