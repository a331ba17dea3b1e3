// The NDI adapter (client, session) against the simulator: full start-up and tracking over a
// pseudo-terminal and over TCP, in BX and TX; missing and out-of-volume tools; faults that
// must be resynchronised; a serial break for a device left at a high rate; reconnection after
// the simulator process is killed and restarted; pivot calibration of the probe.
#include <gtest/gtest.h>

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include "lamina/ndi_adapter/client.hpp"
#include "lamina/ndi_adapter/rom.hpp"
#include "lamina/registration/pivot.hpp"
#include "ndi_sim.hpp"
#include "process.hpp"

using namespace std::chrono_literals;
namespace ndi = lamina::ndi;
namespace sim = lamina::sim::ndi;

namespace {

// Collects a session's frames and link events for the test to inspect.
struct Recorder {
  std::mutex m;
  std::condition_variable cv;
  std::vector<ndi::TrackerFrameData> frames;
  std::vector<ndi::LinkEvent> events;
  std::vector<std::string> log;

  ndi::TrackerSession::FrameCallback on_frame() {
    return [this](const ndi::TrackerFrameData& f) {
      std::lock_guard<std::mutex> lock(m);
      frames.push_back(f);
      cv.notify_all();
    };
  }
  ndi::TrackerSession::LinkCallback on_link() {
    return [this](const ndi::LinkEvent& e) {
      std::lock_guard<std::mutex> lock(m);
      events.push_back(e);
      cv.notify_all();
    };
  }
  ndi::TrackerSession::Logger logger() {
    return [this](const std::string& line) {
      std::lock_guard<std::mutex> lock(m);
      log.push_back(line);
    };
  }
  bool wait_for(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(m);
    return cv.wait_for(lock, timeout, pred);
  }
  std::size_t count(ndi::LinkEvent::Kind k) {
    std::size_t n = 0;
    for (const auto& e : events) n += e.kind == k;
    return n;
  }
  std::string joined_log() {
    std::lock_guard<std::mutex> lock(m);
    std::string s;
    for (const auto& l : log) s += l + "\n";
    return s;
  }
};

ndi::SessionOptions session_options(const std::string& transport, const std::string& where,
                                    int port, ndi::TrackingMode mode, double rate_hz = 20) {
  ndi::SessionOptions o;
  o.rate_hz = rate_hz;
  o.client.transport = transport;
  o.client.device = where;
  o.client.host = "127.0.0.1";
  o.client.port = port;
  o.client.baud = 115200;
  o.client.mode = mode;
  o.client.command_timeout = 500ms;
  o.client.init_timeout = 500ms;
  o.client.reset_timeout = 500ms;
  o.client.tools = {{"M_B", "builtin:M_B"}, {"M_R", "builtin:M_R"}, {"M_P", "builtin:M_P"}};
  o.reconnect_delay = 200ms;
  return o;
}

const ndi::ToolSample* find_tool(const ndi::TrackerFrameData& f, const std::string& id) {
  for (const auto& t : f.tools) {
    if (t.tool_id == id) return &t;
  }
  return nullptr;
}

Eigen::Vector3d position(const ndi::HandleRecord& r) {
  return {r.p_tool_in_tracker_mm[0], r.p_tool_in_tracker_mm[1], r.p_tool_in_tracker_mm[2]};
}

// Runs a session against an in-process simulator and checks the frames against the scene.
void expect_good_tracking(bool tcp, ndi::TrackingMode mode) {
  sim::Scene scene = sim::default_scene();
  sim::Device device(scene);
  sim::ServerOptions so;
  so.tcp = tcp;
  sim::Server server(device, so);
  server.start();
  Recorder rec;
  ndi::TrackerSession session(
      session_options(tcp ? "tcp" : "serial", server.pty_path(), server.port(), mode),
      rec.on_frame(), rec.on_link(), rec.logger());
  session.start();
  ASSERT_TRUE(rec.wait_for([&] { return rec.frames.size() >= 25; }, 15s)) << rec.joined_log();
  session.stop();
  server.stop();
  std::lock_guard<std::mutex> lock(rec.m);
  EXPECT_EQ(rec.count(ndi::LinkEvent::Kind::Connected), 1u);
  EXPECT_EQ(rec.count(ndi::LinkEvent::Kind::Lost), 0u);
  double sum_sq = 0;
  int n = 0;
  for (std::size_t i = 0; i < rec.frames.size(); ++i) {
    const auto& f = rec.frames[i];
    ASSERT_EQ(f.tools.size(), 3u);
    if (i > 0) {
      EXPECT_GT(f.frame_number, rec.frames[i - 1].frame_number)
          << "frames are reported once, in order";
      EXPECT_EQ((f.frame_number - rec.frames[i - 1].frame_number) % 3, 0u)
          << "Vicra: 20 Hz on a 60 Hz counter";
    }
    for (std::size_t k = 0; k < 3; ++k) {
      const auto& t = f.tools[k];
      ASSERT_EQ(t.record.state, ndi::HandleRecord::State::Valid) << t.tool_id;
      EXPECT_EQ(t.record.port_status & 0x31u, 0x31u);
      EXPECT_GT(t.record.rms_error_mm, 0.0);
      EXPECT_EQ(t.record.frame_number, f.frame_number);
    }
    // Static tools: compare with the scene's truth (noise 0.25 mm 3D RMS).
    for (const char* id : {"M_B", "M_R"}) {
      const auto* t = find_tool(f, id);
      ASSERT_NE(t, nullptr);
      for (const auto& st : scene.tools) {
        if (st.tool_id != id) continue;
        const Eigen::Isometry3d T = sim::true_pose(st, 0);
        sum_sq += (position(t->record) - T.translation()).squaredNorm();
        ++n;
        const Eigen::Quaterniond q(t->record.q_tracker_tool[0], t->record.q_tracker_tool[1],
                                   t->record.q_tracker_tool[2], t->record.q_tracker_tool[3]);
        EXPECT_LT(q.angularDistance(Eigen::Quaterniond(T.rotation())), 0.2 * M_PI / 180) << id;
      }
    }
  }
  const double rms = std::sqrt(sum_sq / n);
  EXPECT_GT(rms, 0.1) << "noise is on";
  EXPECT_LT(rms, 0.45) << "0.25 mm RMS noise expected";
}

}  // namespace

TEST(NdiTracking, PseudoTerminalBx) { expect_good_tracking(false, ndi::TrackingMode::BX); }
TEST(NdiTracking, PseudoTerminalTx) { expect_good_tracking(false, ndi::TrackingMode::TX); }
TEST(NdiTracking, TcpBx) { expect_good_tracking(true, ndi::TrackingMode::BX); }
TEST(NdiTracking, TcpTx) { expect_good_tracking(true, ndi::TrackingMode::TX); }

TEST(NdiTracking, MissingToolIsMissingNeverAStalePose) {
  auto scene = sim::default_scene();
  // M_R is occluded from 0.8 s to 1.6 s after boot; M_X has a ROM but is not in the scene.
  for (auto& t : scene.tools) {
    if (t.tool_id == "M_R") t.hidden = {{0.8, 1.6}};
  }
  const auto dir = lamina::testing::temp_dir("ndi_missing");
  ndi::ToolDefinition x = ndi::builtin_tool("M_R");
  x.part_number = "M_X";
  x.markers_mm[3] = {0, 40.0f, 140.0f};
  const auto image = ndi::make_rom_image(x);
  std::ofstream(dir + "/mx.rom", std::ios::binary)
      .write(reinterpret_cast<const char*>(image.data()),
             static_cast<std::streamsize>(image.size()));
  sim::Device device(scene);
  sim::Server server(device, {});
  server.start();
  Recorder rec;
  auto o = session_options("serial", server.pty_path(), 0, ndi::TrackingMode::BX);
  o.client.tools.push_back({"M_X", dir + "/mx.rom"});
  ndi::TrackerSession session(o, rec.on_frame(), rec.on_link(), rec.logger());
  session.start();
  // Until M_R was seen, lost and seen again.
  ASSERT_TRUE(rec.wait_for(
      [&] {
        if (rec.frames.empty()) return false;
        const auto* t = find_tool(rec.frames.back(), "M_R");
        return t && t->record.state == ndi::HandleRecord::State::Valid &&
               rec.frames.back().frame_number > 1.8 * 60;
      },
      15s))
      << rec.joined_log();
  session.stop();
  server.stop();
  std::lock_guard<std::mutex> lock(rec.m);
  int missing = 0;
  for (const auto& f : rec.frames) {
    ASSERT_EQ(f.tools.size(), 4u);
    const auto* mx = find_tool(f, "M_X");
    EXPECT_EQ(mx->record.state, ndi::HandleRecord::State::Missing);
    EXPECT_EQ(position(mx->record), Eigen::Vector3d::Zero());
    const auto* mr = find_tool(f, "M_R");
    const double t_s = f.frame_number / 60.0;  // frame counter is 60 Hz from boot
    if (mr->record.state == ndi::HandleRecord::State::Missing) {
      ++missing;
      EXPECT_EQ(position(mr->record), Eigen::Vector3d::Zero()) << "a missing tool carries no pose";
      EXPECT_EQ(mr->record.frame_number, f.frame_number);
      EXPECT_GE(t_s, 0.8 - 1e-9);
      EXPECT_LT(t_s, 1.6 + 1e-9);
    } else {
      EXPECT_TRUE(t_s < 0.8 + 1e-9 || t_s >= 1.6 - 1e-9) << t_s;
    }
    EXPECT_EQ(find_tool(f, "M_B")->record.state, ndi::HandleRecord::State::Valid);
  }
  EXPECT_GE(missing, 10) << "0.8 s of occlusion at 20 Hz";
}

TEST(NdiTracking, OutOfVolumeIsFlaggedAndWithout0800Missing) {
  auto scene = sim::default_scene();
  for (auto& t : scene.tools) {
    if (t.tool_id == "M_R") t.out_of_volume = {{0, 1e9}};
    if (t.tool_id == "M_P") t.partially_out_of_volume = {{0, 1e9}};
  }
  for (uint16_t option : {uint16_t{0x0801}, uint16_t{0x0001}}) {
    sim::Device device(scene);
    sim::Server server(device, {});
    server.start();
    auto o = session_options("serial", server.pty_path(), 0, ndi::TrackingMode::TX);
    o.client.reply_option = option;
    ndi::ClientSession client(ndi::open_transport(o.client), o.client);
    client.start();
    const auto reply = client.poll();
    client.stop();
    server.stop();
    ASSERT_EQ(reply.handles.size(), 3u);
    const auto& mr = reply.handles[1];
    const auto& mp = reply.handles[2];
    EXPECT_TRUE(mr.out_of_volume());
    EXPECT_EQ(mr.state, option & 0x0800 ? ndi::HandleRecord::State::Valid
                                        : ndi::HandleRecord::State::Missing);
    EXPECT_TRUE(mp.partially_out_of_volume());
    EXPECT_EQ(mp.state, ndi::HandleRecord::State::Valid);
  }
}

TEST(NdiTracking, GarbageAndCrcErrorsResynchronise) {
  sim::Faults faults;
  faults.crc_error = 0.15;
  faults.garbage = 0.2;
  faults.truncate = 0.1;
  faults.silence = 0.05;
  auto scene = sim::default_scene();
  scene.rate_hz = 60;
  scene.frame_increment = 1;
  sim::Device device(scene, faults);
  sim::Server server(device, {});
  server.start();
  Recorder rec;
  auto o = session_options("serial", server.pty_path(), 0, ndi::TrackingMode::BX, 60);
  o.client.command_timeout = 100ms;
  o.failures_before_lost = 5;
  ndi::TrackerSession session(o, rec.on_frame(), rec.on_link(), rec.logger());
  session.start();
  ASSERT_TRUE(rec.wait_for([&] { return rec.frames.size() >= 120; }, 30s)) << rec.joined_log();
  session.stop();
  server.stop();
  EXPECT_GT(session.crc_errors(), 5u) << "the faults did happen";
  EXPECT_GT(session.failed_polls(), 5u);
  std::lock_guard<std::mutex> lock(rec.m);
  const Eigen::Vector3d truth_mb = sim::true_pose(scene.tools[0], 0).translation();
  for (const auto& f : rec.frames) {
    const auto* mb = find_tool(f, "M_B");
    ASSERT_EQ(mb->record.state, ndi::HandleRecord::State::Valid);
    EXPECT_LT((position(mb->record) - truth_mb).norm(), 2.0)
        << "a corrupted reply was never taken for a pose";
  }
}

TEST(NdiTracking, BreakResetsADeviceLeftAtHighBaud) {
  sim::Device device(sim::default_scene());
  sim::Server server(device, {});
  server.start();
  auto o = session_options("serial", server.pty_path(), 0, ndi::TrackingMode::BX);
  {
    ndi::ClientSession first(ndi::open_transport(o.client), o.client);
    first.start();
    first.poll();
    // Crash: no TSTOP, no COMM back to 9600.
  }
  EXPECT_EQ(device.baud(), 115200);
  std::vector<std::string> log;
  ndi::ClientSession second(ndi::open_transport(o.client), o.client,
                            [&](const std::string& l) { log.push_back(l); });
  second.start();
  const auto reply = second.poll();
  EXPECT_EQ(reply.handles.size(), 3u);
  second.stop();
  server.stop();
  bool saw_reset = false;
  for (const auto& l : log) saw_reset |= l.find("RESET") != std::string::npos;
  EXPECT_TRUE(saw_reset) << "the simulator took the flush-and-break for a break and answered RESET";
  EXPECT_EQ(device.baud(), 9600) << "stop() returns the device to 9600";
}

TEST(NdiTracking, InitWithoutAResetReplyStillConnects) {
  // A partial line left in the device ("PHS", no CR) spoils the first INIT (ERROR04); the
  // break then gets no RESET (break detection off, as on a plain pty); INIT again succeeds.
  sim::Device device(sim::default_scene());
  sim::ServerOptions so;
  so.detect_break = false;
  sim::Server server(device, so);
  server.start();
  {
    auto t = ndi::open_serial(server.pty_path(), 9600);
    t->write_all("PHS");
  }
  std::this_thread::sleep_for(100ms);  // let the simulator take the partial line in
  auto o = session_options("serial", server.pty_path(), 0, ndi::TrackingMode::BX);
  std::vector<std::string> log;
  ndi::ClientSession client(ndi::open_transport(o.client), o.client,
                            [&](const std::string& l) { log.push_back(l); });
  client.start();
  EXPECT_EQ(client.poll().handles.size(), 3u);
  client.stop();
  server.stop();
  std::string all;
  for (const auto& l : log) all += l + "\n";
  EXPECT_NE(all.find("bad CRC in command"), std::string::npos) << all;
  EXPECT_NE(all.find("no RESET after the break"), std::string::npos) << all;
}

TEST(NdiTracking, DeviceErrorsAreReadable) {
  sim::Device device(sim::default_scene());
  sim::Server server(device, {});
  server.start();
  auto o = session_options("serial", server.pty_path(), 0, ndi::TrackingMode::BX);
  ndi::ClientSession client(ndi::open_transport(o.client), o.client);
  try {
    client.command("PHSR", "00", 500ms);
    FAIL() << "PHSR before INIT must fail";
  } catch (const ndi::NdiError& e) {
    EXPECT_NE(std::string(e.what()).find("system not initialized"), std::string::npos) << e.what();
  }
  client.command("INIT", "", 500ms);
  try {
    client.command("BX", "0801", 500ms);
    FAIL() << "BX outside tracking must fail";
  } catch (const ndi::NdiError& e) {
    EXPECT_NE(std::string(e.what()).find("command invalid in current mode"), std::string::npos)
        << e.what();
  }
  server.stop();
}

namespace {
int free_tcp_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

bool wait_for_log(const lamina::testing::ChildProcess& p, const std::string& what,
                  std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    if (p.log().find(what) != std::string::npos) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

void reconnect_after_restart(bool tcp) {
  const auto dir = lamina::testing::temp_dir(tcp ? "ndi_restart_tcp" : "ndi_restart_pty");
  const std::string link = dir + "/ndi0";
  const int port = tcp ? free_tcp_port() : 0;
  std::vector<std::string> argv = {LAMINA_EXE, "sim", "ndi", "--seed", "5"};
  if (tcp) {
    argv.insert(argv.end(), {"--tcp", "--port", std::to_string(port)});
  } else {
    argv.insert(argv.end(), {"--link", link});
  }
  auto sim1 = std::make_unique<lamina::testing::ChildProcess>(argv, dir + "/sim1.log");
  ASSERT_TRUE(wait_for_log(*sim1, "ndi sim: ", 10s)) << sim1->log();
  Recorder rec;
  ndi::TrackerSession session(
      session_options(tcp ? "tcp" : "serial", link, port, ndi::TrackingMode::BX), rec.on_frame(),
      rec.on_link(), rec.logger());
  session.start();
  ASSERT_TRUE(rec.wait_for([&] { return rec.frames.size() >= 10; }, 15s)) << rec.joined_log();
  sim1->kill_hard();
  sim1->wait(5000ms);
  ASSERT_TRUE(rec.wait_for([&] { return rec.count(ndi::LinkEvent::Kind::Lost) >= 1; }, 10s))
      << rec.joined_log();
  std::size_t frames_at_loss;
  {
    std::lock_guard<std::mutex> lock(rec.m);
    frames_at_loss = rec.frames.size();
  }
  // While the simulator is down, nothing is reported as tracked.
  std::this_thread::sleep_for(600ms);
  {
    std::lock_guard<std::mutex> lock(rec.m);
    EXPECT_EQ(rec.frames.size(), frames_at_loss);
  }
  if (!tcp) std::filesystem::remove(link);  // a killed simulator leaves its link behind
  lamina::testing::ChildProcess sim2(argv, dir + "/sim2.log");
  ASSERT_TRUE(wait_for_log(sim2, "ndi sim: ", 10s)) << sim2.log();
  ASSERT_TRUE(rec.wait_for([&] { return rec.frames.size() >= frames_at_loss + 10; }, 20s))
      << rec.joined_log();
  session.stop();
  EXPECT_EQ(session.reconnects(), 1u);
  std::lock_guard<std::mutex> lock(rec.m);
  EXPECT_EQ(rec.count(ndi::LinkEvent::Kind::Connected), 2u);
  for (std::size_t i = frames_at_loss; i < rec.frames.size(); ++i) {
    EXPECT_EQ(find_tool(rec.frames[i], "M_B")->record.state, ndi::HandleRecord::State::Valid);
  }
}
}  // namespace

TEST(NdiTracking, ReconnectsAfterTheSimulatorIsKilledAndRestartedPty) {
  reconnect_after_restart(false);
}
TEST(NdiTracking, ReconnectsAfterTheSimulatorIsKilledAndRestartedTcp) {
  reconnect_after_restart(true);
}

TEST(NdiTracking, ProbePivotCalibrationRecoversTipAndPivot) {
  auto scene = sim::default_scene();
  scene.rate_hz = 60;
  scene.frame_increment = 1;
  scene.model = "spectra";
  SCOPED_TRACE("probe pivots about a known point with a known tip offset");
  Eigen::Vector3d pivot_truth = Eigen::Vector3d::Constant(NAN),
                  tip_truth = Eigen::Vector3d::Constant(NAN);
  for (auto& t : scene.tools) {
    if (t.tool_id != "M_P") continue;
    t.period_s = 2.0;
    pivot_truth = t.pivot_mm;
    tip_truth = t.tip_in_tool_mm;
  }
  sim::Device device(scene);
  sim::Server server(device, {});
  server.start();
  Recorder rec;
  ndi::TrackerSession session(
      session_options("serial", server.pty_path(), 0, ndi::TrackingMode::BX, 60), rec.on_frame(),
      rec.on_link(), rec.logger());
  session.start();
  ASSERT_TRUE(rec.wait_for([&] { return rec.frames.size() >= 150; }, 20s)) << rec.joined_log();
  session.stop();
  server.stop();
  std::vector<lamina::registration::ToolPoseSample> poses;
  {
    std::lock_guard<std::mutex> lock(rec.m);
    // One pose every ~1/12 of the cone sweep: distinct enough for the diversity checks.
    for (std::size_t i = 0; i < rec.frames.size() && poses.size() < 12; i += 10) {
      const auto* mp = find_tool(rec.frames[i], "M_P");
      ASSERT_EQ(mp->record.state, ndi::HandleRecord::State::Valid);
      const auto& q = mp->record.q_tracker_tool;
      lamina::registration::ToolPoseSample s;
      s.R_ref_tool = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
      s.p_tool_in_ref_mm = position(mp->record);
      poses.push_back(s);
    }
  }
  ASSERT_GE(poses.size(), 12u);
  const auto cal = lamina::registration::calibrate_pivot(poses);
  EXPECT_LT((cal.t_tool_tip_mm - tip_truth).norm(), 0.6) << cal.t_tool_tip_mm.transpose();
  EXPECT_LT((cal.pivot_in_ref_mm - pivot_truth).norm(), 0.6) << cal.pivot_in_ref_mm.transpose();
  EXPECT_GT(cal.residual_rms_mm, 0.05) << "noise is on";
  EXPECT_LT(cal.residual_rms_mm, 0.6);
}
