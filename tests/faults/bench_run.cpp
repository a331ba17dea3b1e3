#include "bench_run.hpp"

#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "lamina/core/clock.hpp"
#include "lamina/core/host.hpp"
#include "lamina/ur5/comm/stream_framer.hpp"
#include "lamina/ur5/comm/tcp.hpp"
#include "lamina/ur5/rt/rt_packet.hpp"
#include "lamina/urscript/urscript.hpp"
#include "planningPubSubTypes.h"
#include "safetyPubSubTypes.h"
#include "test_components.hpp"

using namespace std::chrono_literals;

namespace lamina::faults {

namespace {

bool wait_for(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    if (pred()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return pred();
}

std::string first_line(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

int run_to_end(const std::vector<std::string>& argv, const std::string& log,
               std::chrono::milliseconds timeout) {
  core::ChildProcess p(argv, log);
  const auto rc = p.wait(timeout);
  return rc ? *rc : -1;
}

}  // namespace

// ------------------------------------------------------------------------------------ arm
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
  wait_for([&] { return (r = standstill_after(since_ns)).has_value(); }, timeout);
  return r;
}

bool ArmWatcher::wait_moving(double speed_m_s, std::chrono::milliseconds timeout) const {
  return wait_for(
      [&] {
        const auto s = latest();
        return s && s->playing && s->speed_m_s > speed_m_s;
      },
      timeout);
}

// ------------------------------------------------------------------------------------ harness
class Console : public core::Component {
 public:
  explicit Console(core::ComponentContext ctx) : Component(std::move(ctx)) {
    program = &declare_output<lamina::MotionProgramPubSubType>("lamina/robot/program", "command");
    command =
        &declare_output<lamina::OperatorCommandPubSubType>("lamina/operator/command", "command");
  }
  core::Output<lamina::MotionProgram>* program = nullptr;
  core::Output<lamina::OperatorCommand>* command = nullptr;
};

struct Harness {
  core::ComponentRegistry registry;
  std::unique_ptr<core::Host> host;
  Console* console = nullptr;
  testing::Collector<lamina::SafetyEventPubSubType>* events = nullptr;
  testing::Collector<lamina::GrindingPathPubSubType>* paths = nullptr;
  testing::Collector<lamina::MotionProgramPubSubType>* programs = nullptr;
  testing::Collector<lamina::SafetyStatusPubSubType>* statuses = nullptr;
  std::mutex m;
  std::vector<std::int64_t> event_received_ns;  // parallel to events->samples (filled lazily)
  int seq = 0;

  explicit Harness(int domain) {
    registry.add<Console>("console", "");
    registry.add<testing::Collector<lamina::SafetyEventPubSubType>>("event_collector", "");
    registry.add<testing::Collector<lamina::GrindingPathPubSubType>>("path_collector", "");
    registry.add<testing::Collector<lamina::MotionProgramPubSubType>>("program_collector", "");
    registry.add<testing::Collector<lamina::SafetyStatusPubSubType>>("status_collector", "");
    core::HostOptions ho;
    ho.domain_id = domain;
    ho.participant_name = "fault_harness";
    ho.heartbeats = false;
    host = std::make_unique<core::Host>(ho);
    console = dynamic_cast<Console*>(&host->add(
        registry, core::ComponentSpec{"console", "console", YAML::Node(YAML::NodeType::Map)}));
    events = dynamic_cast<testing::Collector<lamina::SafetyEventPubSubType>*>(&host->add(
        registry, core::ComponentSpec{"events", "event_collector",
                                      core::make_params({{"topic", "lamina/safety/event"},
                                                         {"profile", "safety"}})}));
    paths = dynamic_cast<testing::Collector<lamina::GrindingPathPubSubType>*>(&host->add(
        registry, core::ComponentSpec{"paths", "path_collector",
                                      core::make_params({{"topic", "lamina/planner/path"},
                                                         {"profile", "latched"}})}));
    programs = dynamic_cast<testing::Collector<lamina::MotionProgramPubSubType>*>(&host->add(
        registry, core::ComponentSpec{"programs", "program_collector",
                                      core::make_params({{"topic", "lamina/robot/program"},
                                                         {"profile", "command"}})}));
    statuses = dynamic_cast<testing::Collector<lamina::SafetyStatusPubSubType>*>(&host->add(
        registry, core::ComponentSpec{"statuses", "status_collector",
                                      core::make_params({{"topic", "lamina/safety/status"},
                                                         {"profile", "heartbeat"}})}));
    host->configure_all();
    host->start_all();
  }
  ~Harness() { host->stop_all(); }

  // Receive times of the events, stamped when first looked at after arrival (polled every 5 ms).
  void stamp_events() {
    std::lock_guard<std::mutex> lock(events->mutex());
    while (event_received_ns.size() < events->samples.size())
      event_received_ns.push_back(core::monotonic_ns());
  }
};

// ------------------------------------------------------------------------------------ bench
const std::vector<std::string>& BenchRun::component_names() {
  static const std::vector<std::string> names = {"volume",       "roi",     "sampler",
                                                 "registration", "planner", "ur5",
                                                 "tracker",      "monitor", "monitor_backup"};
  return names;
}

BenchRun::BenchRun(const std::string& name, BenchConfig config)
    : name_(name), config_(std::move(config)) {
  dir_ = testing::temp_dir("faults_" + name);
  domain_ = testing::test_domain("faults_" + name);
}

BenchRun::~BenchRun() {
  arm_.stop();
  harness_.reset();
  // Components first (the monitors' last stops), then the simulators.
  for (const auto& n : component_names()) {
    if (auto it = processes_.find(n); it != processes_.end() && it->second) it->second->terminate();
  }
  for (const auto& n : component_names()) {
    if (auto it = processes_.find(n); it != processes_.end() && it->second) it->second->wait(3s);
  }
  processes_.clear();
}

std::vector<std::string> BenchRun::component_argv(const std::string& name) const {
  std::vector<std::string> argv = {LAMINA_EXE,
                                   "run",
                                   std::string(LAMINA_SOURCE_DIR) + "/apps/compositions/bench.yaml",
                                   "--only",
                                   name,
                                   "--domain",
                                   std::to_string(domain_)};
  auto set = [&](const std::string& kv) {
    argv.push_back("--set");
    argv.push_back(kv);
  };
  if (name == "volume") set("volume.path=" + dir_ + "/ph/phantom.nrrd");
  if (name == "registration") set("registration.T_robot_tracker=" + T_robot_tracker_);
  if (name == "planner") {
    set("planner.layer_mm=1.0");
    set("planner.scallop_mm=0");
  }
  if (name == "ur5") {
    set("ur5.rt_port=" + std::to_string(rt_port_));
    set("ur5.dashboard_port=" + std::to_string(dashboard_port_));
  }
  // The monitors' own path to the arm (the dashboard accepts several clients).
  if (name == "monitor" || name == "monitor_backup")
    set(name + ".dashboard_port=" + std::to_string(dashboard_port_));
  if (name == "tracker") set("tracker.device=" + dir_ + "/ndi0");
  if (name == "monitor" || name == "monitor_backup") {
    // Not the faults under test here: the grinding force (the simulator's model is being
    // changed) and VM stalls of up to ~130 ms (docs/reference/baseline-dds.md) must not be
    // what stops the arm. 100 ms without a RobotState is still a stall fault.
    set(name + ".force_limit_n=500");
    set(name + ".force_rate_limit_n_s=1000000");
    set(name + ".state_timeout_periods=50");
    set(name + ".state_deadline_ms=110");
    // The tracker adapter starves past 150 ms under ctest -j2 (~25 processes on 2 cores) and
    // R4_marker_missing then stops the arm a few hundred ms into other faults: 300 ms here.
    set(name + ".marker_timeout_ms=300");
    set(name + ".tool_pose_deadline_ms=300");
  }
  for (const auto& kv : config_.sets) {
    if (kv.rfind(name + ".", 0) == 0) set(kv);
  }
  return argv;
}

void BenchRun::start() {
  const std::string exe = LAMINA_EXE;
  ASSERT_EQ(run_to_end({exe, "phantom", "--out", dir_ + "/ph"}, dir_ + "/phantom.log", 60s), 0)
      << testing::read_file(dir_ + "/phantom.log");
  // A 6 x 6 mm box (x/y in the box frame) around the original's centre: a run of ~10-20 s.
  {
    auto box = nlohmann::json::parse(testing::read_file(dir_ + "/ph/box.json"));
    auto& b = box["bounds_mm"];
    const double cx = (b[0].get<double>() + b[1].get<double>()) / 2,
                 cy = (b[2].get<double>() + b[3].get<double>()) / 2;
    b[0] = cx - 3;
    b[1] = cx + 3;
    b[2] = cy - 3;
    b[3] = cy + 3;
    std::ofstream(dir_ + "/box_small.json") << box.dump();
  }
  ASSERT_EQ(run_to_end(
                {"/usr/bin/python3", std::string(LAMINA_SOURCE_DIR) + "/scripts/lib/bench_scene.py",
                 dir_ + "/ph/ground_truth.json", dir_ + "/ph/box.json", "--out-dir", dir_},
                dir_ + "/scene.log", 30s),
            0)
      << testing::read_file(dir_ + "/scene.log");
  const auto bench = nlohmann::json::parse(testing::read_file(dir_ + "/bench.json"));
  T_robot_tracker_ = bench["T_robot_tracker"].dump();

  std::vector<std::string> ur5 = {
      exe, "sim", "ur5", "--volume", dir_ + "/ph/phantom.nrrd", "--start-running", "--port-base",
      "0",
      // the monitor, not the controller's own force protection, must stop the arm here
      "--pstop-force-n", "0", "--verbose", "--T-robot-image"};
  for (const auto& v : bench["T_robot_image_true_row_major"])
    ur5.push_back(std::to_string(v.get<double>()));
  ur5.insert(ur5.end(), config_.ur5_sim_args.begin(), config_.ur5_sim_args.end());
  processes_["sim_ur5"] = std::make_unique<core::ChildProcess>(ur5, dir_ + "/sim_ur5.log");
  // Less tracker noise than the bench's 0.25 mm: with 0.25 mm per marker the 1 mm marker-shift
  // rule fires on noise alone within seconds (a finding, see docs/BENCHMARKS.md).
  std::vector<std::string> ndi = {
      exe,      "sim",          "ndi",        "--scene", dir_ + "/ndi_scene.json",
      "--link", dir_ + "/ndi0", "--noise-mm", "0.05"};
  ndi.insert(ndi.end(), config_.ndi_sim_args.begin(), config_.ndi_sim_args.end());
  processes_["sim_ndi"] = std::make_unique<core::ChildProcess>(ndi, dir_ + "/sim_ndi.log");

  nlohmann::json ports;
  ASSERT_TRUE(wait_for(
      [&] {
        const auto line = first_line(dir_ + "/sim_ur5.log");
        if (line.empty() || line[0] != '{') return false;
        ports = nlohmann::json::parse(line, nullptr, false);
        return ports.is_object() && ports.contains("rt_port");
      },
      15s))
      << testing::read_file(dir_ + "/sim_ur5.log");
  rt_port_ = ports["rt_port"].get<std::uint16_t>();
  dashboard_port_ = ports["dashboard_port"].get<std::uint16_t>();
  ASSERT_TRUE(wait_for([&] { return std::filesystem::exists(dir_ + "/ndi0"); }, 10s))
      << testing::read_file(dir_ + "/sim_ndi.log");
  arm_.start(rt_port_);

  // Jog the arm (as the surgeon does with the pendant, before the system is up) from the UR5's
  // home to 40 mm above the box centre, tool down: the run then grinds within seconds instead
  // of spending them on the transit from home at grinding speed.
  {
    const auto& c = bench["box_centre_robot_mm"];
    const Eigen::Vector3d rv = urscript::tool_rotvec_pointing_down(Eigen::Vector3d::UnitZ());
    char jog[512];
    std::snprintf(jog, sizeof jog,
                  "def jog():\n  set_tcp(p[0, 0, 0.1815, 0, 0, 0])\n  movel(p[%.6f, %.6f, %.6f, "
                  "%.6f, %.6f, %.6f], a=1.0, v=0.25, r=0)\nend\n",
                  c[0].get<double>() / 1000, c[1].get<double>() / 1000,
                  (c[2].get<double>() + 40) / 1000, rv.x(), rv.y(), rv.z());
    auto conn = ur5::comm::TcpConnection::connect("127.0.0.1",
                                                  ports["secondary_port"].get<std::uint16_t>(), 2s);
    ASSERT_TRUE(conn.send_all(std::string(jog), 2s));
    ASSERT_TRUE(arm_.wait_moving(0.01, 5s)) << "the jog did not start" << logs_tail();
    ASSERT_TRUE(arm_.wait_standstill(core::monotonic_ns(), 20s))
        << "the jog did not end" << logs_tail();
  }

  harness_ = std::make_unique<Harness>(domain_);
  for (const auto& n : component_names()) {
    processes_[n] =
        std::make_unique<core::ChildProcess>(component_argv(n), dir_ + "/" + n + ".log");
  }
  // The box; again with a new revision when no verified plan follows (the ROI -> sampler hand-
  // over is occasionally lost at start-up on this VM: seen by hand too, not this suite's fault).
  bool planned = false;
  for (int revision = 1; revision <= 3 && !planned; ++revision) {
    ASSERT_EQ(run_to_end({exe, "operator", "box", dir_ + "/box_small.json", "--domain",
                          std::to_string(domain_), "--timeout", "60", "--revision",
                          std::to_string(revision)},
                         dir_ + "/operator_box.log", 70s),
              0)
        << testing::read_file(dir_ + "/operator_box.log") << logs_tail();
    planned = harness_->paths->wait_until(
        [&] {
          return !harness_->paths->samples.empty() && harness_->paths->samples.back().verified();
        },
        20s);
  }
  ASSERT_TRUE(planned) << "no verified plan" << logs_tail();
  ASSERT_TRUE(
      harness_->programs->wait_until([&] { return !harness_->programs->samples.empty(); }, 10s))
      << "the planner's MotionProgram never arrived" << logs_tail();
}

void BenchRun::arm_and_execute() {
  const auto plan_hash = plan()->plan_hash().to_string();
  // Re-arm until the primary says armed; every monitor hears every re-arm (the backup too,
  // though exclusive ownership hides its answer).
  ASSERT_TRUE(wait_for(
      [&] {
        std::size_t before = 0;
        {
          std::lock_guard<std::mutex> lock(harness_->events->mutex());
          before = harness_->events->samples.size();
        }
        lamina::OperatorCommand c;
        c.command_id("rearm-" + std::to_string(++harness_->seq));
        c.action(lamina::OPERATOR_REARM);
        c.operator_id("fault-suite");
        harness_->console->command->publish(c);
        return harness_->events->wait_until(
            [&] {
              for (std::size_t i = before; i < harness_->events->samples.size(); ++i) {
                const auto& e = harness_->events->samples[i];
                if (e.rule().to_string() == "operator_rearm" && e.armed()) return true;
              }
              return false;
            },
            500ms);
      },
      30s))
      << "the monitor never armed:\n"
      <<
      [&] {
        std::string s;
        for (const auto& l : event_lines()) s += l + "\n";
        return s;
      }()
      << logs_tail();
  // The backup's SafetyEvents are hidden behind the primary's (exclusive ownership); its own
  // SafetyStatus is not: re-arm until it says armed. Discovery can be one-sided for a second on
  // this VM, so the backup may not have heard the first re-arms.
  ASSERT_TRUE(wait_for(
      [&] {
        if (monitor_armed("monitor_backup")) return true;
        lamina::OperatorCommand again;
        again.command_id("rearm-" + std::to_string(++harness_->seq));
        again.action(lamina::OPERATOR_REARM);
        again.operator_id("fault-suite");
        harness_->console->command->publish(again);
        std::this_thread::sleep_for(300ms);
        return monitor_armed("monitor_backup");
      },
      30s))
      << "the backup monitor never armed" << logs_tail();
  std::this_thread::sleep_for(600ms);  // past the startup stops' repeats (5 x 100 ms)
  harness_->stamp_events();            // the start-up stops are not the faults' stops
  sim_log_mark_ = testing::read_file(dir_ + "/sim_ur5.log").size();
  execute(plan_hash);
  ASSERT_TRUE(arm_.wait_moving(0.002, 10s)) << "the arm never moved" << logs_tail();
}

bool BenchRun::monitor_armed(const std::string& name) const {
  std::lock_guard<std::mutex> lock(harness_->statuses->mutex());
  const auto& all = harness_->statuses->samples;
  for (auto it = all.rbegin(); it != all.rend(); ++it) {
    if (it->monitor_name().to_string() == name) return it->armed();
  }
  return false;
}

void BenchRun::execute(const std::string& plan_hash) {
  lamina::OperatorCommand c;
  c.command_id("execute-" + std::to_string(++harness_->seq));
  c.action(lamina::OPERATOR_EXECUTE);
  c.plan_hash(plan_hash);
  c.operator_id("fault-suite");
  harness_->console->command->publish(c);
}

core::ChildProcess& BenchRun::process(const std::string& name) { return *processes_.at(name); }

void BenchRun::kill_hard(const std::string& name) { processes_.at(name)->kill_hard(); }

void BenchRun::restart(const std::string& name) {
  processes_[name].reset();
  processes_[name] = std::make_unique<core::ChildProcess>(component_argv(name),
                                                          dir_ + "/" + name + ".restart.log");
}

void BenchRun::signal(const std::string& name, int sig) { ::kill(processes_.at(name)->pid(), sig); }

std::optional<lamina::GrindingPath> BenchRun::plan() const {
  std::lock_guard<std::mutex> lock(harness_->paths->mutex());
  if (harness_->paths->samples.empty()) return std::nullopt;
  return harness_->paths->samples.back();
}

std::optional<lamina::MotionProgram> BenchRun::program() const {
  std::lock_guard<std::mutex> lock(harness_->programs->mutex());
  for (auto it = harness_->programs->samples.rbegin(); it != harness_->programs->samples.rend();
       ++it) {
    if (it->program_id().to_string().rfind("forged", 0) != 0) return *it;
  }
  return std::nullopt;
}

void BenchRun::publish_program(const lamina::MotionProgram& p) {
  lamina::MotionProgram copy = p;
  harness_->console->program->publish(copy);
}

std::optional<std::pair<std::string, std::string>> BenchRun::first_stop_event_after(
    std::int64_t since_ns, std::chrono::milliseconds timeout) const {
  std::optional<std::pair<std::string, std::string>> r;
  wait_for(
      [&] {
        harness_->stamp_events();
        std::lock_guard<std::mutex> lock(harness_->events->mutex());
        for (std::size_t i = 0;
             i < harness_->events->samples.size() && i < harness_->event_received_ns.size(); ++i) {
          const auto& e = harness_->events->samples[i];
          if (harness_->event_received_ns[i] < since_ns || e.severity() != lamina::SAFETY_STOP)
            continue;
          r = std::make_pair(e.rule().to_string(), e.header().source().to_string());
          return true;
        }
        return false;
      },
      timeout);
  return r;
}

bool BenchRun::wait_waypoint(int index, std::chrono::milliseconds timeout) const {
  const std::string needle = "textmsg: lamina:wp:" + std::to_string(index);
  return wait_for(
      [&] {
        return testing::read_file(dir_ + "/sim_ur5.log").find(needle, sim_log_mark_) !=
               std::string::npos;
      },
      timeout);
}

void BenchRun::stamp_events() { harness_->stamp_events(); }

std::vector<double> BenchRun::sim_stop_times_s() const {
  std::ifstream in(dir_ + "/sim_ur5.log");
  std::string line;
  std::vector<double> out;
  const std::string tag = "[sim ur5 t=";
  while (std::getline(in, line)) {
    if (line.rfind(tag, 0) != 0) continue;
    if (line.find("] stopl(") == std::string::npos &&
        line.find("aborted: dashboard stop") == std::string::npos)
      continue;
    out.push_back(std::stod(line.substr(tag.size())));
  }
  return out;
}

std::vector<std::string> BenchRun::event_lines() const {
  std::lock_guard<std::mutex> lock(harness_->events->mutex());
  std::vector<std::string> out;
  for (const auto& e : harness_->events->samples) {
    out.push_back(e.header().source().to_string() + " " + e.rule().to_string() +
                  (e.armed() ? " armed: " : " not armed: ") + e.message().to_string());
  }
  return out;
}

std::pair<double, double> BenchRun::floor_z_mm(const Eigen::Vector3d& tip_mm) const {
  const auto p = plan();
  double best_d = 1e18, z = 0;
  for (const auto& w : p->waypoints()) {
    const double dx = w.tip_robot_mm().x() - tip_mm.x(), dy = w.tip_robot_mm().y() - tip_mm.y();
    const double d = std::hypot(dx, dy);
    if (d < best_d) {
      best_d = d;
      z = w.tip_robot_mm().z() - w.floor_clearance_mm();
    }
  }
  return {z, best_d};
}

std::string BenchRun::stop_ur5_sim_and_summary() {
  auto& sim = *processes_.at("sim_ur5");
  sim.terminate();
  sim.wait(5s);
  std::ifstream in(dir_ + "/sim_ur5.log");
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '{') last = line;
  }
  return last;
}

std::string BenchRun::logs_tail() const {
  std::string out;
  for (const auto& [name, p] : processes_) {
    std::ifstream in(p->log_path());
    std::vector<std::string> lines;
    std::string line;
    while (std::getline(in, line)) lines.push_back(line);
    out += "\n--- " + name + " (" + p->log_path() + ")\n";
    for (std::size_t i = lines.size() > 8 ? lines.size() - 8 : 0; i < lines.size(); ++i)
      out += lines[i] + "\n";
  }
  return out;
}

// ------------------------------------------------------------------------------------ table
namespace {
std::mutex table_m;
std::vector<FaultRow> table;
}  // namespace

void record_row(const FaultRow& row) {
  char ms[32];
  if (row.standstill_ms >= 0) {
    std::snprintf(ms, sizeof ms, "%.1f", row.standstill_ms);
  } else {
    std::snprintf(ms, sizeof ms, "never");
  }
  std::printf("| %s | %s | %s | %s | %s |\n", row.fault.c_str(), row.rule.c_str(), ms,
              row.pass ? "pass" : "FAIL", row.note.c_str());
  std::fflush(stdout);
  std::lock_guard<std::mutex> lock(table_m);
  table.push_back(row);
  if (const char* path = std::getenv("LAMINA_FAULTS_TABLE")) {
    std::ofstream(path, std::ios::app)
        << "| " << row.fault << " | " << row.rule << " | " << ms << " | "
        << (row.pass ? "pass" : "FAIL") << " | " << row.note << " |\n";
  }
}

void print_table() {
  std::lock_guard<std::mutex> lock(table_m);
  if (table.empty()) return;
  std::printf(
      "\n| fault | detected by rule | fault -> arm standing still (ms) | result | note "
      "|\n|---|---|---|---|---|\n");
  for (const auto& r : table) {
    char ms[32];
    if (r.standstill_ms >= 0) {
      std::snprintf(ms, sizeof ms, "%.1f", r.standstill_ms);
    } else {
      std::snprintf(ms, sizeof ms, "never");
    }
    std::printf("| %s | %s | %s | %s | %s |\n", r.fault.c_str(), r.rule.c_str(), ms,
                r.pass ? "pass" : "FAIL", r.note.c_str());
  }
}

}  // namespace lamina::faults
