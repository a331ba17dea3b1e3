// The whole stop chain with the arm moving: the UR5 simulator (in this process, ephemeral
// loopback ports), the ur5_adapter component (this process) and the safety_monitor in its own
// process (this executable re-run with --safety-monitor-child). During a verified, operator-
// executed, armed program the robot state stream is stalled, or its packets are corrupted
// (NaN doubles, which the adapter drops, so the monitor sees the state go missing); the test
// asserts the simulated arm stands still and prints the time from the fault to standstill.
// Both state interfaces: RTDE (30004, the default) and the real-time port (30003).
#include <gtest/gtest.h>

#include <filesystem>
#include <thread>

#include "lamina/core/clock.hpp"
#include "lamina/core/host.hpp"
#include "lamina/ur5/ur5_adapter_component.hpp"
#include "planningPubSubTypes.h"
#include "process.hpp"
#include "registrationPubSubTypes.h"
#include "robotPubSubTypes.h"
#include "safetyPubSubTypes.h"
#include "test_components.hpp"
#include "ur5_simulator.hpp"

using namespace std::chrono_literals;
using lamina::core::ComponentSpec;

namespace {

class Console : public lamina::core::Component {
 public:
  explicit Console(lamina::core::ComponentContext ctx) : Component(std::move(ctx)) {
    const auto prefix = params().require<std::string>("topic_prefix");
    path = &declare_output<lamina::GrindingPathPubSubType>(prefix + "/planner/path", "latched");
    registration =
        &declare_output<lamina::RegistrationPubSubType>(prefix + "/registration/result", "latched");
    program =
        &declare_output<lamina::MotionProgramPubSubType>(prefix + "/robot/program", "command");
    command =
        &declare_output<lamina::OperatorCommandPubSubType>(prefix + "/operator/command", "command");
  }
  lamina::core::Output<lamina::GrindingPath>* path = nullptr;
  lamina::core::Output<lamina::Registration>* registration = nullptr;
  lamina::core::Output<lamina::MotionProgram>* program = nullptr;
  lamina::core::Output<lamina::OperatorCommand>* command = nullptr;
};

enum class Fault { Stall, Corrupt };

void run_fault(Fault fault, const std::string& interface, const std::string& salt) {
  lamina::sim::ur5::SimOptions so;
  so.version = "5.11";
  so.rt_port = so.secondary_port = so.dashboard_port = so.rtde_port = 0;
  so.start_running = true;
  lamina::sim::ur5::Ur5Simulator sim(so);
  sim.start();

  const int domain = lamina::testing::test_domain(salt);
  const std::string prefix = "lamina/test/arm_" + salt + "_" + std::to_string(domain);
  // 10 periods (20 ms): the fault must be what stops the arm, not a VM stall of a few ms.
  // The monitor's parameters go to the child process on its command line, as YAML text.
  const std::string monitor_yaml = YAML::Dump(lamina::core::make_params(
      {{"topic_prefix", prefix}, {"state_timeout_periods", 10}, {"state_deadline_ms", 20}}));
  const std::string exe = lamina::core::self_executable();
  const std::string log = lamina::testing::temp_dir("safety_arm_" + salt) + "/monitor.log";
  lamina::testing::ChildProcess monitor(
      {exe, "--safety-monitor-child", std::to_string(domain), prefix, monitor_yaml}, log);

  lamina::core::ComponentRegistry registry;
  lamina::ur5::register_components(registry);
  registry.add<Console>("console", "");
  registry.add<lamina::testing::Collector<lamina::SafetyEventPubSubType>>("event_collector", "");
  registry.add<lamina::testing::Collector<lamina::MotionStatusPubSubType>>("status_collector", "");
  lamina::core::HostOptions ho;
  ho.domain_id = domain;
  ho.participant_name = "arm_stop_test";
  ho.heartbeats = false;
  lamina::core::Host host(ho);
  host.add(registry,
           ComponentSpec{"robot", "ur5_adapter",
                         lamina::core::make_params({{"topic_prefix", prefix},
                                                    {"interface", interface},
                                                    {"rt_port", sim.rt_port()},
                                                    {"rtde_port", sim.rtde_port()},
                                                    {"script_port", sim.secondary_port()},
                                                    {"dashboard_port", sim.dashboard_port()}})});
  auto* console = dynamic_cast<Console*>(&host.add(
      registry,
      ComponentSpec{"console", "console", lamina::core::make_params({{"topic_prefix", prefix}})}));
  auto* events = dynamic_cast<lamina::testing::Collector<lamina::SafetyEventPubSubType>*>(&host.add(
      registry, ComponentSpec{"events", "event_collector",
                              lamina::core::make_params(
                                  {{"topic", prefix + "/safety/event"}, {"profile", "safety"}})}));
  auto* status = dynamic_cast<lamina::testing::Collector<lamina::MotionStatusPubSubType>*>(
      &host.add(registry,
                ComponentSpec{"status", "status_collector",
                              lamina::core::make_params({{"topic", prefix + "/robot/motion_status"},
                                                         {"profile", "latched"}})}));
  host.configure_all();
  host.start_all();

  auto wait_for = [](const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      if (pred()) return true;
      std::this_thread::sleep_for(1ms);
    }
    return false;
  };
  ASSERT_TRUE(wait_for(
      [&] {
        return console->command->matched_readers() >= 2 && console->path->matched_readers() >= 1 &&
               (interface == "rtde" ? sim.snapshot().rtde_clients : sim.snapshot().rt_clients) > 0;
      },
      15s))
      << lamina::testing::read_file(log);

  // A verified plan from where the TCP is: 20 mm along +x_R at 10 mm/s, floor 1 mm below.
  const Eigen::Vector3d start_m = sim.snapshot().tcp_position_m;
  lamina::GrindingPath path;
  path.plan_hash("plan-arm");
  path.registration_id("reg-arm");
  path.verified(true);
  path.up_direction_robot().z(1.0);
  path.v_max_mm_s(10.0);
  for (int i = 0; i <= 4; ++i) {
    lamina::Waypoint w;
    w.tip_robot_mm().x(start_m.x() * 1000 + 5.0 * i);
    w.tip_robot_mm().y(start_m.y() * 1000);
    w.tip_robot_mm().z(start_m.z() * 1000);
    w.speed_mm_s(10.0);
    w.blend_radius_mm(0.5);
    w.floor_clearance_mm(1.0);
    path.waypoints().push_back(w);
  }
  lamina::Registration reg;
  reg.registration_id("reg-arm");
  reg.valid(true);
  console->registration->publish(reg);
  console->path->publish(path);
  int seq = 0;
  auto command = [&](lamina::OperatorAction a) {
    lamina::OperatorCommand c;
    c.command_id("cmd-" + std::to_string(++seq));
    c.action(a);
    c.plan_hash("plan-arm");
    c.operator_id("surgeon");
    console->command->publish(c);
  };
  // Arm the monitor (its startup stop has reached the adapter by now or will before EXECUTE).
  ASSERT_TRUE(wait_for(
      [&] {
        command(lamina::OPERATOR_REARM);
        return events->wait_until(
            [&] { return !events->samples.empty() && events->samples.back().armed(); }, 300ms);
      },
      10s))
      << lamina::testing::read_file(log);
  std::this_thread::sleep_for(300ms);  // past the startup stop's repeats
  console->program->publish(*std::make_unique<lamina::MotionProgram>(
      lamina::ur5::make_motion_program(path, "prog-arm", 0, 0, 0)));
  ASSERT_TRUE(status->wait_until(
      [&] {
        return !status->samples.empty() && status->samples.back().message().to_string().find(
                                               "program received") != std::string::npos;
      },
      5s));
  command(lamina::OPERATOR_EXECUTE);
  ASSERT_TRUE(wait_for([&] { return sim.snapshot().tcp_velocity_m_s.norm() > 0.008; }, 5s))
      << "the arm never moved";
  ASSERT_TRUE(events->samples.back().armed()) << events->samples.back().message().to_string();

  const std::int64_t fault_ns = lamina::core::monotonic_ns();
  if (fault == Fault::Stall) {
    sim.stall_stream(400ms);
  } else {
    sim.corrupt_next_packets(200);
  }
  ASSERT_TRUE(wait_for(
      [&] {
        const auto s = sim.snapshot();
        return s.stopl_received > 0 && s.tcp_velocity_m_s.norm() == 0.0;
      },
      3s))
      << "the arm did not stop; monitor log:\n"
      << lamina::testing::read_file(log);
  const double ms = static_cast<double>(lamina::core::monotonic_ns() - fault_ns) * 1e-6;
  const Eigen::Vector3d travelled = sim.snapshot().tcp_position_m - start_m;
  std::printf("%s, %s: fault -> arm standing still %.1f ms (travelled %.2f mm of 20)\n",
              interface.c_str(),
              fault == Fault::Stall ? "stream stalled" : "packets corrupted (NaN)", ms,
              travelled.norm() * 1000);
  EXPECT_LT(travelled.x(), 0.0195) << "the arm ran to the end: it was not stopped";
  // The stop was the monitor's, for the missing state.
  ASSERT_TRUE(events->wait_until(
      [&] {
        for (const auto& e : events->samples) {
          if (e.rule().to_string() == "R1_robot_state_missing") return true;
        }
        return false;
      },
      2s));
  host.stop_all();
  sim.stop();
}

}  // namespace

TEST(SafetyArmStop, StalledStateStreamStopsTheMovingArm) {
  run_fault(Fault::Stall, "rtde", "stall");
}
TEST(SafetyArmStop, CorruptStatePacketsStopTheMovingArm) {
  run_fault(Fault::Corrupt, "rtde", "corrupt");
}
TEST(SafetyArmStop, StalledRealtimeStreamStopsTheMovingArm) {
  run_fault(Fault::Stall, "realtime", "stall30003");
}
TEST(SafetyArmStop, CorruptRealtimePacketsStopTheMovingArm) {
  run_fault(Fault::Corrupt, "realtime", "corrupt30003");
}
