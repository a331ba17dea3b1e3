// The ur5_adapter component on real Fast DDS (loopback, pid-derived domain, test-named topics)
// against the simulator on ephemeral ports: RobotState arrives at the robot's rate; a program
// runs only after an operator EXECUTE naming its plan; a StopCommand stops the simulated arm;
// a dropped connection is a FAULT, and after the reconnect the arm stays halted until a new
// EXECUTE.
#include <gtest/gtest.h>

#include <thread>

#include "lamina/core/host.hpp"
#include "lamina/ur5/ur5_adapter_component.hpp"
#include "planningPubSubTypes.h"
#include "process.hpp"
#include "robotPubSubTypes.h"
#include "safetyPubSubTypes.h"
#include "test_components.hpp"
#include "ur5_simulator.hpp"

using namespace std::chrono_literals;
using lamina::core::ComponentSpec;
using lamina::core::Host;
using lamina::testing::Collector;

namespace {

// Publishes what an operator console and a safety monitor would (from the test thread).
class Console : public lamina::core::Component {
 public:
  explicit Console(lamina::core::ComponentContext ctx) : Component(std::move(ctx)) {
    const auto prefix = params().require<std::string>("topic_prefix");
    program =
        &declare_output<lamina::MotionProgramPubSubType>(prefix + "/robot/program", "command");
    command =
        &declare_output<lamina::OperatorCommandPubSubType>(prefix + "/operator/command", "command");
    stop = &declare_output<lamina::StopCommandPubSubType>(prefix + "/safety/stop", "safety");
  }
  lamina::core::Output<lamina::MotionProgram>* program = nullptr;
  lamina::core::Output<lamina::OperatorCommand>* command = nullptr;
  lamina::core::Output<lamina::StopCommand>* stop = nullptr;
};

lamina::GrindingPath make_path(const Eigen::Vector3d& start_m, double length_mm,
                               double speed_mm_s) {
  lamina::GrindingPath path;
  path.plan_hash("plan-abc123");
  path.verified(true);
  path.up_direction_robot().z(1.0);
  for (int i = 0; i <= 4; ++i) {
    lamina::Waypoint w;
    w.tip_robot_mm().x(start_m.x() * 1000 + length_mm * i / 4.0);
    w.tip_robot_mm().y(start_m.y() * 1000);
    w.tip_robot_mm().z(start_m.z() * 1000);
    w.speed_mm_s(speed_mm_s);
    w.blend_radius_mm(0.5);
    path.waypoints().push_back(w);
  }
  return path;
}

struct Fixture {
  lamina::sim::ur5::Ur5Simulator sim;
  lamina::core::ComponentRegistry registry;
  std::unique_ptr<Host> host;
  Collector<lamina::RobotStatePubSubType>* states = nullptr;
  Collector<lamina::MotionStatusPubSubType>* status = nullptr;
  Collector<lamina::ContactMeasurementPubSubType>* contacts = nullptr;
  Console* console = nullptr;
  int seq = 0;

  static lamina::sim::ur5::SimOptions sim_options(const std::string& version) {
    lamina::sim::ur5::SimOptions o;
    o.version = version;
    o.rt_port = o.secondary_port = o.dashboard_port = o.rtde_port = 0;
    o.start_running = true;
    return o;
  }

  explicit Fixture(const std::string& salt, const std::string& version = "5.11",
                   const std::string& interface = "rtde")
      : sim(sim_options(version)) {
    sim.start();
    lamina::ur5::register_components(registry);
    registry.add<Collector<lamina::RobotStatePubSubType>>("state_collector", "");
    registry.add<Collector<lamina::MotionStatusPubSubType>>("status_collector", "");
    registry.add<Collector<lamina::ContactMeasurementPubSubType>>("contact_collector", "");
    registry.add<Console>("console", "");
    const int domain = lamina::testing::test_domain(salt);
    const std::string prefix = "lamina/test/ur5_" + salt + "_" + std::to_string(domain);
    lamina::core::HostOptions ho;
    ho.domain_id = domain;
    ho.participant_name = "ur5_test";
    ho.heartbeats = false;
    host = std::make_unique<Host>(ho);
    host->add(registry,
              ComponentSpec{
                  "robot", "ur5_adapter",
                  lamina::core::make_params(
                      {{"topic_prefix", prefix},
                       {"interface", interface},
                       {"rt_port", sim.rt_port()},
                       {"rtde_port", sim.rtde_port()},
                       {"script_port", interface == "rtde" ? sim.secondary_port() : sim.rt_port()},
                       {"dashboard_port", sim.dashboard_port()},
                       {"version", version},
                       {"stall_timeout_ms", 150},
                       {"backoff_initial_ms", 20},
                       {"backoff_max_ms", 200}})});
    states = dynamic_cast<Collector<lamina::RobotStatePubSubType>*>(&host->add(
        registry, ComponentSpec{"states", "state_collector",
                                lamina::core::make_params({{"topic", prefix + "/robot/state"},
                                                           {"profile", "telemetry"}})}));
    status = dynamic_cast<Collector<lamina::MotionStatusPubSubType>*>(&host->add(
        registry,
        ComponentSpec{"status", "status_collector",
                      lamina::core::make_params(
                          {{"topic", prefix + "/robot/motion_status"}, {"profile", "latched"}})}));
    contacts = dynamic_cast<Collector<lamina::ContactMeasurementPubSubType>*>(&host->add(
        registry, ComponentSpec{"contacts", "contact_collector",
                                lamina::core::make_params({{"topic", prefix + "/robot/contact"},
                                                           {"profile", "latched"}})}));
    console = dynamic_cast<Console*>(
        &host->add(registry, ComponentSpec{"console", "console",
                                           lamina::core::make_params({{"topic_prefix", prefix}})}));
    host->configure_all();
    host->start_all();
  }
  ~Fixture() {
    host->stop_all();
    sim.stop();
  }

  bool wait_matched() {
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (std::chrono::steady_clock::now() < until) {
      if (console->program->matched_readers() > 0 && console->command->matched_readers() > 0 &&
          console->stop->matched_readers() > 0)
        return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  }
  void command(lamina::OperatorAction action, const std::string& plan) {
    lamina::OperatorCommand c;
    c.command_id("cmd-" + std::to_string(++seq));
    c.action(action);
    c.plan_hash(plan);
    c.operator_id("surgeon");
    console->command->publish(c);
  }
  void speed_slider(double fraction) {
    lamina::OperatorCommand c;
    c.command_id("cmd-" + std::to_string(++seq));
    c.action(lamina::OPERATOR_SET_SPEED_SLIDER);
    c.speed_fraction(fraction);
    c.operator_id("surgeon");
    console->command->publish(c);
  }
  void stop_command(lamina::StopKind kind) {
    lamina::StopCommand s;
    s.channel("operator");
    s.command_id("stop-" + std::to_string(++seq));
    s.kind(kind);
    s.rule("operator");
    s.reason("test");
    console->stop->publish(s);
  }
  bool wait_status(lamina::MotionState state, std::chrono::milliseconds timeout,
                   const std::string& contains = "") {
    return status->wait_until(
        [&] {
          return !status->samples.empty() && status->samples.back().state() == state &&
                 status->samples.back().message().to_string().find(contains) != std::string::npos;
        },
        timeout);
  }
  std::string last_status() {
    std::lock_guard<std::mutex> lock(status->mutex());
    return status->samples.empty() ? "" : status->samples.back().message().to_string();
  }
  bool wait_sim(const std::function<bool(const lamina::sim::ur5::SimSnapshot&)>& pred,
                std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      if (pred(sim.snapshot())) return true;
      std::this_thread::sleep_for(5ms);
    }
    return false;
  }
};

}  // namespace

TEST(Ur5AdapterDds, RobotStateArrivesAtTheRobotRateWithTheSimulatorsPose) {
  Fixture f("state");
  ASSERT_TRUE(f.states->wait_until([&] { return f.states->samples.size() >= 200; }, 10s));
  const auto snap = f.sim.snapshot();
  std::lock_guard<std::mutex> lock(f.states->mutex());
  const auto& s = f.states->samples.back();
  EXPECT_TRUE(s.connected());
  EXPECT_EQ(s.robot_mode(), 7);
  EXPECT_EQ(s.safety_mode(), 1);
  EXPECT_EQ(s.header().frame_id().to_string(), "R");
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(s.tcp_position_m()[static_cast<std::size_t>(k)], snap.tcp_position_m[k], 1e-9);
  // 500 Hz: consecutive samples 2 ms apart in controller time (best effort may drop a few).
  const auto& v = f.states->samples;
  const double span = v.back().controller_time_s() - v[v.size() - 100].controller_time_s();
  EXPECT_NEAR(span, 99 * 0.002, 0.05);
}

// CB3 (3.15, 1140-byte packets) through the component: RobotState at 125 Hz, and a program
// runs to completion with its waypoints reported (the other tests use the e-Series layout).
TEST(Ur5AdapterDds, Cb3StateAt125HzAndAProgramCompletes) {
  Fixture f("cb3", "3.15");
  ASSERT_TRUE(f.wait_matched());
  ASSERT_TRUE(f.states->wait_until([&] { return f.states->samples.size() >= 150; }, 10s));
  {
    std::lock_guard<std::mutex> lock(f.states->mutex());
    const auto& v = f.states->samples;
    EXPECT_TRUE(v.back().connected());
    const double span = v.back().controller_time_s() - v[v.size() - 100].controller_time_s();
    EXPECT_NEAR(span, 99 * 0.008, 0.1) << "125 Hz in controller time";
  }
  const Eigen::Vector3d start = f.sim.snapshot().tcp_position_m;
  auto program =
      lamina::ur5::make_motion_program(make_path(start, 10.0, 10.0), "prog-cb3", 0, 0, 0);
  f.console->program->publish(program);
  ASSERT_TRUE(f.wait_status(lamina::MOTION_IDLE, 5s, "waiting for an operator EXECUTE"))
      << f.last_status();
  f.command(lamina::OPERATOR_EXECUTE, "plan-abc123");
  ASSERT_TRUE(f.wait_status(lamina::MOTION_COMPLETED, 15s)) << f.last_status();
  EXPECT_LT((f.sim.snapshot().tcp_position_m - (start + Eigen::Vector3d(0.010, 0, 0))).norm(),
            1e-6);
  std::lock_guard<std::mutex> lock(f.status->mutex());
  EXPECT_EQ(f.status->samples.back().current_waypoint(), 4u);
}

TEST(Ur5AdapterDds, ExecutesOnlyOnOperatorCommandStopsOnStopAndNeverResumesSilently) {
  Fixture f("motion");
  ASSERT_TRUE(f.wait_matched());
  ASSERT_TRUE(f.states->wait_until([&] { return !f.states->samples.empty(); }, 10s));
  const Eigen::Vector3d start = f.sim.snapshot().tcp_position_m;
  auto program = lamina::ur5::make_motion_program(make_path(start, 20.0, 10.0), "prog-1", 0, 0, 0);
  f.console->program->publish(program);
  ASSERT_TRUE(f.wait_status(lamina::MOTION_IDLE, 5s, "waiting for an operator EXECUTE"))
      << f.last_status();
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(f.sim.snapshot().programs_received, 0u) << "a program must not run without EXECUTE";

  f.command(lamina::OPERATOR_EXECUTE, "some-other-plan");
  ASSERT_TRUE(f.wait_status(lamina::MOTION_IDLE, 5s, "EXECUTE refused")) << f.last_status();
  EXPECT_EQ(f.sim.snapshot().programs_received, 0u);

  f.command(lamina::OPERATOR_EXECUTE, "plan-abc123");
  ASSERT_TRUE(f.wait_status(lamina::MOTION_RUNNING, 5s)) << f.last_status();
  ASSERT_TRUE(f.wait_sim([](const auto& s) { return s.tcp_velocity_m_s.norm() > 0.009; }, 5s));

  // Stop during motion: the arm halts.
  f.stop_command(lamina::STOP_MOTION);
  ASSERT_TRUE(f.wait_status(lamina::MOTION_STOPPED, 5s)) << f.last_status();
  ASSERT_TRUE(f.wait_sim(
      [](const auto& s) { return s.tcp_velocity_m_s.norm() == 0.0 && !s.program_running; }, 2s));
  EXPECT_GE(f.sim.snapshot().stopl_received, 1u);
  const Eigen::Vector3d halted = f.sim.snapshot().tcp_position_m;
  EXPECT_LT((halted - start).x(), 0.0199);
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ((f.sim.snapshot().tcp_position_m - halted).norm(), 0.0);

  // A new explicit EXECUTE runs it again; then the connection drops in the middle.
  f.command(lamina::OPERATOR_EXECUTE, "plan-abc123");
  ASSERT_TRUE(f.wait_status(lamina::MOTION_RUNNING, 5s)) << f.last_status();
  ASSERT_TRUE(f.wait_sim(
      [](const auto& s) { return s.program_running && s.tcp_velocity_m_s.norm() > 0.009; }, 5s));
  const auto before = f.sim.snapshot();
  f.sim.drop_connections(300ms);
  ASSERT_TRUE(f.wait_status(lamina::MOTION_FAULT, 5s, "connection lost")) << f.last_status();
  ASSERT_TRUE(f.states->wait_until([&] { return !f.states->samples.back().connected(); }, 2s))
      << "connected=false not published";
  // After the reconnect the adapter halts the arm (stopl) and does not resend the program.
  ASSERT_TRUE(
      f.wait_sim([&](const auto& s) { return s.stopl_received > before.stopl_received; }, 5s));
  ASSERT_TRUE(f.states->wait_until([&] { return f.states->samples.back().connected(); }, 5s));
  ASSERT_TRUE(f.wait_sim(
      [](const auto& s) { return !s.program_running && s.tcp_velocity_m_s.norm() == 0.0; }, 2s));
  std::this_thread::sleep_for(500ms);
  EXPECT_EQ(f.sim.snapshot().programs_received, before.programs_received) << "silent resume";
  EXPECT_FALSE(f.sim.snapshot().program_running);

  // Only a new EXECUTE moves it; this time it runs to completion.
  f.command(lamina::OPERATOR_EXECUTE, "plan-abc123");
  ASSERT_TRUE(f.wait_status(lamina::MOTION_COMPLETED, 15s)) << f.last_status();
  std::lock_guard<std::mutex> lock(f.status->mutex());
  EXPECT_EQ(f.status->samples.back().current_waypoint(), 4u);
  EXPECT_EQ(f.status->samples.back().waypoint_count(), 5u);
  EXPECT_EQ(f.status->samples.back().plan_hash().to_string(), "plan-abc123");
  EXPECT_LT((f.sim.snapshot().tcp_position_m - (start + Eigen::Vector3d(0.020, 0, 0))).norm(),
            1e-6);
}

// The offset correction's guarded move (MotionProgram.stop_on_force_n): down from an entry at
// 5 mm/s; a force pushed on the tool (the simulator's force knob, as bone meeting the burr) stops
// it where it was, the arm goes back up to the entry, and the contact is reported there.
TEST(Ur5AdapterDds, AGuardedMoveStopsAtItsForceGoesBackToItsEntryAndReportsWhere) {
  Fixture f("guarded");
  ASSERT_TRUE(f.wait_matched());
  ASSERT_TRUE(f.states->wait_until([&] { return !f.states->samples.empty(); }, 10s));
  const Eigen::Vector3d home = f.sim.snapshot().tcp_position_m;
  auto guarded = [&](const std::string& hash) {
    lamina::GrindingPath path;
    path.plan_hash(hash);
    path.verified(true);
    path.up_direction_robot().z(1.0);
    for (const auto& [dz_mm, v] : {std::pair{0.0, 20.0}, {-5.0, 20.0}, {-15.0, 5.0}}) {
      lamina::Waypoint w;
      w.tip_robot_mm().x(home.x() * 1000);
      w.tip_robot_mm().y(home.y() * 1000);
      w.tip_robot_mm().z(home.z() * 1000 + dz_mm);
      w.speed_mm_s(v);
      path.waypoints().push_back(w);
    }
    auto program = lamina::ur5::make_motion_program(path, "guarded-" + hash, 0, 0, 0);
    program.stop_on_force_n(2.0);
    f.console->program->publish(program);
  };
  guarded("approach-1");
  ASSERT_TRUE(f.wait_status(lamina::MOTION_IDLE, 5s, "waiting for an operator EXECUTE"));
  f.command(lamina::OPERATOR_EXECUTE, "approach-1");
  // 8 mm down (3 into the slow part) the tool meets 5 N.
  ASSERT_TRUE(
      f.wait_sim([&](const auto& s) { return s.tcp_position_m.z() < home.z() - 0.008; }, 10s));
  const double pushed_z = f.sim.snapshot().tcp_position_m.z();
  f.sim.push_tool({0, 0, 5.0}, 100ms);
  ASSERT_TRUE(f.wait_status(lamina::MOTION_COMPLETED, 10s, "done")) << f.last_status();
  EXPECT_NE(f.last_status().find("contact at"), std::string::npos) << f.last_status();
  ASSERT_TRUE(f.contacts->wait_until([&] { return !f.contacts->samples.empty(); }, 5s));
  {
    std::lock_guard<std::mutex> lock(f.contacts->mutex());
    const auto& c = f.contacts->samples.back();
    EXPECT_TRUE(c.found());
    EXPECT_EQ(c.plan_hash().to_string(), "approach-1");
    EXPECT_GE(c.force_n(), 2.0);
    // Where the force came: within a few 500 Hz states at 5 mm/s of where it was pushed.
    EXPECT_NEAR(c.contact_tcp_robot_mm()[2], 1000 * pushed_z, 0.1);
  }
  // Back at the entry, standing.
  EXPECT_LT((f.sim.snapshot().tcp_position_m - home).norm(), 1e-4);
  EXPECT_FALSE(f.sim.snapshot().program_running);

  // No force all the way down: reported as no contact, and back up too.
  guarded("approach-2");
  ASSERT_TRUE(f.wait_status(lamina::MOTION_IDLE, 5s, "waiting for an operator EXECUTE"));
  f.command(lamina::OPERATOR_EXECUTE, "approach-2");
  ASSERT_TRUE(f.wait_status(lamina::MOTION_COMPLETED, 15s, "done")) << f.last_status();
  ASSERT_TRUE(f.contacts->wait_until(
      [&] { return f.contacts->samples.back().plan_hash().to_string() == "approach-2"; }, 5s));
  std::lock_guard<std::mutex> lock(f.contacts->mutex());
  EXPECT_FALSE(f.contacts->samples.back().found());
  EXPECT_NEAR(f.contacts->samples.back().contact_tcp_robot_mm()[2], 1000 * home.z() - 15.0, 0.05);
  EXPECT_LT((f.sim.snapshot().tcp_position_m - home).norm(), 1e-4);
}

TEST(Ur5AdapterDds, StopAndPowerOffCutsArmPower) {
  Fixture f("poweroff");
  ASSERT_TRUE(f.wait_matched());
  ASSERT_TRUE(f.states->wait_until([&] { return !f.states->samples.empty(); }, 10s));
  f.stop_command(lamina::STOP_AND_POWER_OFF);
  ASSERT_TRUE(f.wait_sim([](const auto& s) { return s.robot_mode == 3; }, 5s))
      << "robot not powered off";
  ASSERT_TRUE(f.states->wait_until([&] { return f.states->samples.back().robot_mode() == 3; }, 2s));
  // Power back on through the operator command: dashboard power on + brake release.
  f.command(lamina::OPERATOR_POWER_ON, "");
  ASSERT_TRUE(f.wait_sim([](const auto& s) { return s.robot_mode == 7; }, 5s));
}

TEST(Ur5AdapterDds, ProtectiveStopDuringMotionIsReportedAndNeedsANewExecute) {
  Fixture f("pstop");
  ASSERT_TRUE(f.wait_matched());
  ASSERT_TRUE(f.states->wait_until([&] { return !f.states->samples.empty(); }, 10s));
  const Eigen::Vector3d start = f.sim.snapshot().tcp_position_m;
  f.console->program->publish(*std::make_unique<lamina::MotionProgram>(
      lamina::ur5::make_motion_program(make_path(start, 20.0, 10.0), "prog-2", 0, 0, 0)));
  ASSERT_TRUE(f.wait_status(lamina::MOTION_IDLE, 5s, "waiting")) << f.last_status();
  f.command(lamina::OPERATOR_EXECUTE, "plan-abc123");
  ASSERT_TRUE(f.wait_status(lamina::MOTION_RUNNING, 5s)) << f.last_status();
  ASSERT_TRUE(f.wait_sim([](const auto& s) { return s.tcp_velocity_m_s.norm() > 0.005; }, 5s));
  f.sim.trigger_protective_stop("collision");
  ASSERT_TRUE(f.wait_status(lamina::MOTION_STOPPED, 5s, "PROTECTIVE_STOP")) << f.last_status();
  // EXECUTE while protective-stopped is refused.
  f.command(lamina::OPERATOR_EXECUTE, "plan-abc123");
  ASSERT_TRUE(
      f.wait_status(lamina::MOTION_STOPPED, 5s, "EXECUTE refused: safety mode PROTECTIVE_STOP"))
      << f.last_status();
  EXPECT_EQ(f.sim.snapshot().programs_received, 1u);
}

// The surgeon's speed override goes to the controller's speed slider over RTDE and comes back
// in RobotState as the fraction the controller applies; outside [0, 1] it is refused.
TEST(Ur5AdapterDds, SpeedOverrideSetsTheControllersSliderAndComesBackInRobotState) {
  Fixture f("slider");
  ASSERT_TRUE(f.wait_matched());
  ASSERT_TRUE(f.states->wait_until([&] { return f.states->samples.size() >= 10; }, 10s));
  f.speed_slider(0.5);
  ASSERT_TRUE(f.wait_sim([](const auto& s) { return s.speed_slider_fraction == 0.5; }, 5s));
  ASSERT_TRUE(f.states->wait_until(
      [&] { return f.states->samples.back().target_speed_fraction() == 0.5; }, 5s));
  EXPECT_EQ(f.states->samples.back().speed_scaling(), 0.5);
  ASSERT_TRUE(f.wait_status(lamina::MOTION_IDLE, 5s, "speed override 50 %"));
  f.speed_slider(1.5);
  ASSERT_TRUE(f.wait_status(lamina::MOTION_IDLE, 5s, "speed override refused")) << f.last_status();
  EXPECT_EQ(f.sim.snapshot().speed_slider_fraction, 0.5) << "the refused value never went out";
}

// The legacy path: the state over 30003 (no RTDE connection at all), and no speed slider there.
TEST(Ur5AdapterDds, OnTheRealtimeInterfaceStateFlowsAndTheSliderIsRefused) {
  Fixture f("realtime", "5.11", "realtime");
  ASSERT_TRUE(f.wait_matched());
  ASSERT_TRUE(f.states->wait_until([&] { return f.states->samples.size() >= 100; }, 10s));
  const auto snap = f.sim.snapshot();
  EXPECT_GE(snap.rt_clients, 1u);
  EXPECT_EQ(snap.rtde_connections_accepted, 0u);
  f.speed_slider(0.5);
  ASSERT_TRUE(f.wait_status(lamina::MOTION_IDLE, 5s, "needs interface rtde")) << f.last_status();
  EXPECT_EQ(f.sim.snapshot().speed_slider_fraction, 1.0);
}
