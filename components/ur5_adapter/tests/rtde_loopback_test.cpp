// RTDE end to end on loopback: the adapter's driver (its RTDE client) against the simulator's
// RTDE server, for CB3 (125 Hz) and e-Series (500 Hz): negotiation in both protocol versions,
// recipes accepted and refused with the field named, the cadence on the controller's clock, the
// decoded state equal to what the controller sent, the speed slider scaling the motion, a
// reconnect that negotiates again (recipes and slider re-sent), stalls and garbage dropped.
// The server's output layout is checked against bytes written out by hand.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <condition_variable>
#include <cstring>
#include <mutex>
#include <thread>

#include "lamina/ur5/comm/tcp.hpp"
#include "lamina/ur5/control/rtde_session.hpp"
#include "lamina/ur5/control/ur_driver.hpp"
#include "lamina/urscript/urscript.hpp"
#include "rtde_server.hpp"
#include "ur5_simulator.hpp"

using namespace std::chrono_literals;
namespace rt = lamina::ur5::rt;
namespace rtde = lamina::ur5::rtde;
namespace scr = lamina::urscript;
using lamina::sim::ur5::SimOptions;
using lamina::sim::ur5::Ur5Simulator;
using lamina::ur5::control::DriverOptions;
using lamina::ur5::control::StateInterface;
using lamina::ur5::control::UrDriver;

namespace {

SimOptions sim_options(const std::string& version) {
  SimOptions o;
  o.version = version;
  o.rt_port = o.secondary_port = o.dashboard_port = o.rtde_port = 0;
  o.start_running = true;
  return o;
}

struct Recorder {
  std::mutex m;
  std::condition_variable cv;
  std::vector<rt::RtState> states;
  int connects = 0, disconnects = 0;
  std::string last_drop_why;
  std::vector<std::string> texts;
  bool wait(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(m);
    return cv.wait_for(lock, timeout, pred);
  }
  std::size_t count() {
    std::lock_guard<std::mutex> lock(m);
    return states.size();
  }
};

std::unique_ptr<UrDriver> rtde_driver(const Ur5Simulator& sim, Recorder& rec,
                                      double frequency_hz = 0) {
  DriverOptions o;
  o.state_interface = StateInterface::kRtde;
  o.rtde_port = sim.rtde_port();
  o.rt_port = sim.rt_port();
  o.script_port = sim.secondary_port();
  o.dashboard_port = sim.dashboard_port();
  o.rtde_frequency_hz = frequency_hz;
  o.stall_timeout = 150ms;
  o.backoff_initial = 20ms;
  o.backoff_max = 100ms;
  auto d = std::make_unique<UrDriver>(
      o,
      [&rec](const rt::RtState& s, std::int64_t) {
        std::lock_guard<std::mutex> lock(rec.m);
        if (rec.states.size() < 200000) rec.states.push_back(s);
        rec.cv.notify_all();
      },
      [&rec](bool up, const std::string& why) {
        std::lock_guard<std::mutex> lock(rec.m);
        (up ? rec.connects : rec.disconnects)++;
        if (!up) rec.last_drop_why = why;
        rec.cv.notify_all();
      },
      [&rec](const rtde::TextMessage& t) {
        std::lock_guard<std::mutex> lock(rec.m);
        rec.texts.push_back(t.message);
      });
  d->start();
  return d;
}

// One long movel along +x at `speed_mm_s` from where the TCP is.
std::string long_move(const Ur5Simulator& sim, double speed_mm_s, double distance_mm) {
  const auto snap = sim.snapshot();
  scr::ScriptWaypoint w;
  w.tip_robot_mm = snap.tcp_position_m * 1000.0 + Eigen::Vector3d(distance_mm, 0, 0);
  w.speed_mm_s = speed_mm_s;
  scr::ProgramOptions o;
  o.tool_rotvec_rad = snap.tcp_rotvec_rad;
  o.acceleration_m_s2 = 0.5;
  return scr::generate_program({w}, o);
}

double speed_mm_s(const rt::RtState& s) {
  return 1000.0 *
         Eigen::Vector3d(s.tcp_speed_actual[0], s.tcp_speed_actual[1], s.tcp_speed_actual[2])
             .norm();
}

}  // namespace

class RtdeLoopback : public ::testing::TestWithParam<std::string> {};

TEST_P(RtdeLoopback, StreamsEveryCycleAtTheControllersRateWithTheStateItSent) {
  Ur5Simulator sim(sim_options(GetParam()));
  sim.start();
  Recorder rec;
  auto driver = rtde_driver(sim, rec);
  ASSERT_TRUE(rec.wait([&] { return rec.states.size() >= 300; }, 10s)) << rec.last_drop_why;
  driver->stop();
  const auto session = driver->rtde_session();
  EXPECT_EQ(session.protocol, 2);
  EXPECT_EQ(session.version.major, static_cast<std::uint32_t>(sim.version().major));
  EXPECT_DOUBLE_EQ(session.frequency_hz, 1.0 / sim.period_s());  // 125 CB3, 500 e-Series
  std::lock_guard<std::mutex> lock(rec.m);
  std::size_t compared = 0;
  for (std::size_t i = 1; i < rec.states.size(); ++i) {
    const auto& got = rec.states[i];
    ASSERT_NEAR(got.time_s - rec.states[i - 1].time_s, sim.period_s(), 1e-9)
        << "one package per controller cycle, none lost (package " << i << ")";
    const auto sent = sim.sent_state(got.time_s);
    if (!sent) continue;
    ++compared;
    EXPECT_EQ(got.tcp_pose_actual, sent->tcp_pose_actual);
    EXPECT_EQ(got.tcp_speed_actual, sent->tcp_speed_actual);
    EXPECT_EQ(got.tcp_force, sent->tcp_force);
    EXPECT_EQ(got.q_actual_rad, sent->q_actual_rad);
    EXPECT_EQ(got.qd_actual_rad_s, sent->qd_actual_rad_s);
    EXPECT_EQ(got.robot_mode, sent->robot_mode);
    EXPECT_EQ(got.safety_mode, sent->safety_mode);
    EXPECT_TRUE(got.has_program_state);
    EXPECT_EQ(got.program_state, sent->program_state);
    EXPECT_TRUE(got.has_target_speed_fraction);
    EXPECT_EQ(got.has_safety_status, sim.version().e_series() || sim.version().minor >= 10);
  }
  EXPECT_GE(compared, 200u);
}

TEST_P(RtdeLoopback, ARequestedFrequencyIsEveryNthCycle) {
  Ur5Simulator sim(sim_options(GetParam()));
  sim.start();
  Recorder rec;
  auto driver = rtde_driver(sim, rec, 25.0);
  ASSERT_TRUE(rec.wait([&] { return rec.states.size() >= 20; }, 10s)) << rec.last_drop_why;
  driver->stop();
  std::lock_guard<std::mutex> lock(rec.m);
  for (std::size_t i = 1; i < rec.states.size(); ++i)
    EXPECT_NEAR(rec.states[i].time_s - rec.states[i - 1].time_s, 0.04, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Series, RtdeLoopback, ::testing::Values("3.15", "5.11"));

TEST(RtdeLoopbackNegotiation, AnOlderControllerIsSpokenToInProtocol1) {
  auto o = sim_options("3.15");
  o.rtde_max_protocol = 1;
  Ur5Simulator sim(o);
  sim.start();
  Recorder rec;
  auto driver = rtde_driver(sim, rec);
  ASSERT_TRUE(rec.wait([&] { return rec.states.size() >= 50; }, 10s)) << rec.last_drop_why;
  EXPECT_EQ(driver->rtde_session().protocol, 1);
  EXPECT_EQ(driver->rtde_session().frequency_hz, 125.0);
  // Protocol 1 carries no recipe id; the slider still goes through.
  ASSERT_TRUE(driver->set_speed_slider(0.4));
  ASSERT_TRUE(rec.wait(
      [&] { return !rec.states.empty() && rec.states.back().target_speed_fraction == 0.4; }, 5s));
  EXPECT_EQ(sim.snapshot().speed_slider_fraction, 0.4);
}

TEST(RtdeLoopbackNegotiation, AFieldTheControllerLacksRefusesTheRecipeByName) {
  Ur5Simulator sim(sim_options("5.11"));
  sim.make_rtde_output_unavailable("actual_TCP_force");
  sim.start();
  Recorder rec;
  auto driver = rtde_driver(sim, rec);
  ASSERT_TRUE(rec.wait([&] { return rec.disconnects >= 1; }, 5s));
  std::this_thread::sleep_for(300ms);  // retries with backoff, every one refused
  driver->stop();
  std::lock_guard<std::mutex> lock(rec.m);
  EXPECT_TRUE(rec.states.empty()) << "no state from a refused recipe";
  EXPECT_EQ(rec.connects, 0);
  EXPECT_NE(rec.last_drop_why.find("output recipe"), std::string::npos) << rec.last_drop_why;
  EXPECT_NE(rec.last_drop_why.find("actual_TCP_force (NOT_FOUND)"), std::string::npos)
      << rec.last_drop_why;
  EXPECT_GE(driver->counters().rtde_refusals.load(), 2u) << "retried";
  EXPECT_EQ(sim.snapshot().rtde_starts, 0u);
}

TEST(RtdeLoopbackNegotiation, ASecondClientFindsTheSliderInUseUntilTheFirstLeaves) {
  Ur5Simulator sim(sim_options("5.11"));
  sim.start();
  Recorder first, second;
  auto a = rtde_driver(sim, first);
  ASSERT_TRUE(first.wait([&] { return first.states.size() >= 10; }, 10s));
  auto b = rtde_driver(sim, second);
  ASSERT_TRUE(second.wait([&] { return second.disconnects >= 1; }, 5s));
  {
    std::lock_guard<std::mutex> lock(second.m);
    EXPECT_NE(second.last_drop_why.find("speed_slider_mask (IN_USE)"), std::string::npos)
        << second.last_drop_why;
    EXPECT_NE(second.last_drop_why.find("speed_slider_fraction (IN_USE)"), std::string::npos);
    EXPECT_TRUE(second.states.empty());
  }
  a->stop();  // the controller frees the fields of a closed connection
  EXPECT_TRUE(second.wait([&] { return second.states.size() >= 10; }, 10s)) << second.last_drop_why;
}

TEST(RtdeLoopbackSlider, TheSpeedSliderScalesTheSpeedTheArmMoves) {
  Ur5Simulator sim(sim_options("5.11"));
  sim.start();
  Recorder rec;
  auto driver = rtde_driver(sim, rec);
  ASSERT_TRUE(rec.wait([&] { return rec.states.size() >= 10; }, 10s));
  ASSERT_TRUE(driver->set_speed_slider(0.5));
  ASSERT_TRUE(rec.wait([&] { return rec.states.back().target_speed_fraction == 0.5; }, 5s));
  ASSERT_TRUE(driver->send_script(long_move(sim, 40.0, 30.0)));
  ASSERT_TRUE(rec.wait([&] { return speed_mm_s(rec.states.back()) > 19.0; }, 5s));
  std::this_thread::sleep_for(200ms);
  std::size_t from = rec.count();
  std::this_thread::sleep_for(200ms);
  double peak_half = 0;
  {
    std::lock_guard<std::mutex> lock(rec.m);
    for (std::size_t i = from; i < rec.states.size(); ++i) {
      peak_half = std::max(peak_half, speed_mm_s(rec.states[i]));
      EXPECT_DOUBLE_EQ(rec.states[i].speed_scaling, 0.5);
    }
  }
  EXPECT_NEAR(peak_half, 20.0, 0.2) << "40 mm/s programmed, slider at 50 %";
  // The surgeon raises the override: the same move speeds up to what was programmed.
  ASSERT_TRUE(driver->set_speed_slider(1.0));
  ASSERT_TRUE(rec.wait([&] { return speed_mm_s(rec.states.back()) > 39.0; }, 5s));
  from = rec.count();
  std::this_thread::sleep_for(100ms);
  double peak_full = 0;
  {
    std::lock_guard<std::mutex> lock(rec.m);
    for (std::size_t i = from; i < rec.states.size(); ++i)
      peak_full = std::max(peak_full, speed_mm_s(rec.states[i]));
  }
  EXPECT_NEAR(peak_full, 40.0, 0.2);
  EXPECT_EQ(sim.snapshot().speed_slider_updates, 2u);
  driver->stop();
}

TEST(RtdeLoopbackSlider, ASliderOutsideZeroToOneIsRefusedBeforeItIsSent) {
  lamina::ur5::control::RtdeSessionInfo s;
  s.protocol = 2;
  s.inputs.id = 2;
  s.inputs.names = {"speed_slider_mask", "speed_slider_fraction"};
  s.inputs.types = {rtde::FieldType::kUint32, rtde::FieldType::kDouble};
  EXPECT_THROW(lamina::ur5::control::speed_slider_package(s, 1.5), rtde::RtdeError);
  EXPECT_THROW(lamina::ur5::control::speed_slider_package(s, -0.1), rtde::RtdeError);
  EXPECT_NO_THROW(lamina::ur5::control::speed_slider_package(s, 0.0));
}

TEST(RtdeLoopbackReconnect, AReconnectNegotiatesAgainAndResendsTheSlider) {
  Ur5Simulator sim(sim_options("5.11"));
  sim.start();
  Recorder rec;
  auto driver = rtde_driver(sim, rec);
  ASSERT_TRUE(rec.wait([&] { return rec.states.size() >= 10; }, 10s));
  ASSERT_TRUE(driver->set_speed_slider(0.3));
  ASSERT_TRUE(rec.wait([&] { return rec.states.back().target_speed_fraction == 0.3; }, 5s));
  sim.drop_connections(100ms);
  ASSERT_TRUE(rec.wait([&] { return rec.disconnects >= 1; }, 5s));
  const std::size_t before = rec.count();
  ASSERT_TRUE(rec.wait([&] { return rec.connects >= 2 && rec.states.size() >= before + 100; }, 10s))
      << "packages flow again after the reconnect: " << rec.last_drop_why;
  const auto snap = sim.snapshot();
  EXPECT_EQ(snap.rtde_output_recipes, 2u) << "the recipe was set up again";
  EXPECT_EQ(snap.rtde_starts, 2u);
  EXPECT_EQ(driver->counters().speed_slider_sends.load(), 2u) << "the slider went out again";
  EXPECT_EQ(snap.speed_slider_fraction, 0.3);
  driver->stop();
}

TEST(RtdeLoopbackFaults, AStalledStreamIsDroppedAndGarbageCounted) {
  Ur5Simulator sim(sim_options("5.11"));
  sim.start();
  Recorder rec;
  auto driver = rtde_driver(sim, rec);
  ASSERT_TRUE(rec.wait([&] { return rec.states.size() >= 10; }, 10s));
  sim.stall_stream(500ms);
  ASSERT_TRUE(rec.wait([&] { return rec.disconnects >= 1; }, 5s));
  {
    std::lock_guard<std::mutex> lock(rec.m);
    EXPECT_NE(rec.last_drop_why.find("RTDE stream stalled"), std::string::npos)
        << rec.last_drop_why;
  }
  ASSERT_TRUE(rec.wait([&] { return rec.connects >= 2; }, 10s));
  const auto bad_before = driver->counters().bad_packets.load();
  sim.corrupt_next_packets(5);  // NaN doubles: counted, never handed on
  std::this_thread::sleep_for(200ms);
  EXPECT_GE(driver->counters().bad_packets.load() - bad_before, 5u);
  std::lock_guard<std::mutex> lock(rec.m);
  for (const auto& s : rec.states) ASSERT_TRUE(std::isfinite(s.tcp_pose_actual[0]));
}

// The server's output package for {timestamp, robot_mode, runtime_state} written out byte by
// byte from UR's layout (size, 'U', recipe id, big-endian DOUBLE, INT32, UINT32), not from the
// encoder.
TEST(RtdeServerLayout, AnOutputPackageHasUrsLayout) {
  lamina::sim::ur5::RtdeSession session(1);
  lamina::sim::ur5::RtdeServerConfig config;
  config.version = {5, 11, 0, 0};
  lamina::sim::ur5::RtdeInputs inputs;
  std::vector<std::uint8_t> replies;
  rtde::PackageReader reader;
  auto feed = [&](const std::vector<std::uint8_t>& bytes) {
    reader.feed(bytes.data(), bytes.size());
    session.handle(*reader.next(), config, inputs, replies);
  };
  feed(rtde::request_protocol_version(2));
  feed(rtde::setup_outputs(2, 0, {"timestamp", "robot_mode", "runtime_state"}));
  feed(rtde::start());
  const std::vector<std::uint8_t> expected_replies = {
      0x00, 0x04, 'V', 0x01,  // protocol 2 accepted
      0x00, 0x17, 'O', 0x01, 'D', 'O', 'U', 'B', 'L', 'E', ',', 'I',
      'N',  'T',  '3', '2',  ',', 'U', 'I', 'N', 'T', '3', '2',  // recipe 1 and its types
      0x00, 0x04, 'S', 0x01};                                    // START accepted
  EXPECT_EQ(replies, expected_replies);
  rt::RtState s;
  s.time_s = 16412.206;  // 0x40D0070D2F1A9FBE, URCL's captured timestamp
  s.robot_mode = rt::robot_mode::kRunning;
  s.program_state = rt::program_state::kPlaying;
  std::vector<std::uint8_t> out;
  session.append_outputs(0, s, inputs, false, out);
  const std::vector<std::uint8_t> expected = {0x00, 0x14, 'U',  0x01, 0x40, 0xD0, 0x07,
                                              0x0D, 0x2F, 0x1A, 0x9F, 0xBE, 0x00, 0x00,
                                              0x00, 0x07, 0x00, 0x00, 0x00, 0x02};
  EXPECT_EQ(out, expected);
}

// PAUSE stops a session's outputs and START resumes them; a setup while started is refused
// (recipe id 0) with the reason as a text message; a protocol request above what the
// controller serves is refused and the session stays at protocol 1.
TEST(RtdeServerLayout, PauseStopsTheOutputsAndSetupWhileStartedIsRefused) {
  lamina::sim::ur5::RtdeSession session(1);
  lamina::sim::ur5::RtdeServerConfig config;
  config.version = {5, 11, 0, 0};
  lamina::sim::ur5::RtdeInputs inputs;
  std::vector<std::uint8_t> replies;
  rtde::PackageReader reader;
  auto feed = [&](const std::vector<std::uint8_t>& bytes) {
    replies.clear();
    reader.feed(bytes.data(), bytes.size());
    session.handle(*reader.next(), config, inputs, replies);
    rtde::PackageReader r;
    r.feed(replies.data(), replies.size());
    std::vector<rtde::Package> out;
    while (auto p = r.next()) out.push_back(*p);
    return out;
  };
  config.max_protocol = 1;
  auto v = feed(rtde::request_protocol_version(2));
  ASSERT_EQ(v.size(), 1u);
  EXPECT_FALSE(rtde::parse_accepted(v[0], rtde::PackageType::kRequestProtocolVersion));
  EXPECT_EQ(session.protocol(), 1);
  config.max_protocol = 2;
  ASSERT_TRUE(rtde::parse_accepted(feed(rtde::request_protocol_version(2))[0],
                                   rtde::PackageType::kRequestProtocolVersion));
  feed(rtde::setup_outputs(2, 0, {"timestamp"}));
  ASSERT_TRUE(rtde::parse_accepted(feed(rtde::start())[0], rtde::PackageType::kStart));
  rt::RtState s;
  std::vector<std::uint8_t> out;
  session.append_outputs(1, s, inputs, false, out);
  EXPECT_FALSE(out.empty());
  const auto refused = feed(rtde::setup_outputs(2, 0, {"actual_q"}));
  ASSERT_EQ(refused.size(), 2u);  // the warning, then the refusal
  EXPECT_NE(rtde::parse_text_message(refused[0]).message.find("setup while started"),
            std::string::npos);
  EXPECT_THROW(rtde::parse_setup_reply(refused[1], 2, {"actual_q"}), rtde::RtdeError);
  ASSERT_TRUE(rtde::parse_accepted(feed(rtde::pause())[0], rtde::PackageType::kPause));
  out.clear();
  session.append_outputs(2, s, inputs, false, out);
  EXPECT_TRUE(out.empty()) << "no package while paused";
  feed(rtde::start());
  session.append_outputs(3, s, inputs, false, out);
  EXPECT_FALSE(out.empty());
}
