#include "whole_run.hpp"

#include <signal.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "lamina/core/errors.hpp"

namespace lamina::bench {

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// The first line of `path` that parses as a JSON object with `key`, waiting up to `timeout`.
std::optional<nlohmann::json> wait_json(const std::string& path, const std::string& key,
                                        std::chrono::milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (Clock::now() < until) {
    std::istringstream in(read_text(path));
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] != '{') continue;
      try {
        auto j = nlohmann::json::parse(line);
        if (j.contains(key)) return j;
      } catch (const nlohmann::json::exception&) {}
    }
    std::this_thread::sleep_for(50ms);
  }
  return std::nullopt;
}

int run_to_end(const std::vector<std::string>& argv, const std::string& log,
               std::chrono::milliseconds timeout) {
  core::ChildProcess p(argv, log);
  return p.wait(timeout).value_or(-1);
}

}  // namespace

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> monitor_lateness(const std::string& run_dir) {
  std::vector<std::string> found;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(run_dir, ec)) {
    if (entry.path().extension() != ".log") continue;
    std::istringstream in(read_text(entry.path().string()));
    for (std::string line; std::getline(in, line);) {
      const auto at = line.find("check loop lateness at stop: ");
      const auto who = line.find("[monitor");
      if (at == std::string::npos || who == std::string::npos) continue;
      const auto who_end = line.find(']', who);
      found.push_back(line.substr(who, who_end - who + 1) + " " + line.substr(at + 29));
    }
  }
  std::sort(found.begin(), found.end());
  return found;
}

void check_ur_interface(const std::string& name) {
  if (name != "rtde" && name != "realtime")
    throw core::InvalidArgument("--ur-interface must be rtde or realtime, got '" + name + "'");
}

std::string stop_rule(const std::string& stop_line) {
  const auto open = stop_line.find('['), close = stop_line.find(']');
  return open != std::string::npos && close != std::string::npos && close > open
             ? stop_line.substr(open + 1, close - open - 1)
             : stop_line;
}

BusyLoops::BusyLoops(int count) {
  for (int i = 0; i < count; ++i) {
    threads_.emplace_back([this] {
      volatile std::uint64_t n = 0;
      while (spinning_.load(std::memory_order_relaxed)) n = n + 1;
    });
  }
}

void BusyLoops::stop() {
  spinning_ = false;
  for (auto& t : threads_) t.join();
  threads_.clear();
}

WholeRunScene make_scene(const std::string& dir, double box_half_mm) {
  const std::string exe = core::self_executable();
  const std::string root = LAMINA_SOURCE_DIR;
  std::filesystem::create_directories(dir);
  if (run_to_end({exe, "phantom", "--out", dir + "/ph"}, dir + "/phantom.log", 120s) != 0)
    throw core::RuntimeFailure("lamina phantom failed: " + dir + "/phantom.log");
  if (run_to_end({"/usr/bin/python3", root + "/scripts/lib/bench_scene.py",
                  dir + "/ph/ground_truth.json", dir + "/ph/box.json", "--out-dir", dir},
                 dir + "/scene.log", 60s) != 0)
    throw core::RuntimeFailure("bench_scene.py failed: " + dir + "/scene.log");
  WholeRunScene s;
  s.dir = dir;
  s.volume = dir + "/ph/phantom.nrrd";
  s.ndi_scene = dir + "/ndi_scene.json";
  auto box = nlohmann::json::parse(read_text(dir + "/ph/box.json"));
  for (int axis = 0; axis < 2; ++axis) {
    auto& b = box["bounds_mm"];
    const double c = (b[2 * axis].get<double>() + b[2 * axis + 1].get<double>()) / 2;
    b[2 * axis] = c - box_half_mm;
    b[2 * axis + 1] = c + box_half_mm;
  }
  s.box = dir + "/box_small.json";
  std::ofstream(s.box) << box.dump(1);
  s.world = dir + "/world.json";
  return s;
}

void register_robot_by_touch(WholeRunScene& scene, int domain, const std::string& ur_interface) {
  const std::string dir = scene.dir + "/lab_registration";
  scene.robot_record.clear();
  WholeRunOptions o;
  o.ur_interface = ur_interface;
  WholeRun run(scene, dir, domain, o);
  if (!run.ok()) throw core::RuntimeFailure("the lab's robot registration: " + run.error());
  if (run.calibrate_probe() != 0)
    throw core::RuntimeFailure("the probe's calibration failed: " + dir + "/probe_calibration.log");
  if (run.register_robot() != 0)
    throw core::RuntimeFailure("the robot's touch registration failed: " + dir +
                               "/robot_registration.log");
  const std::string record = dir + "/robot_base_marker.json";
  for (int i = 0; i < 200 && !std::filesystem::exists(record); ++i)
    std::this_thread::sleep_for(50ms);
  if (!std::filesystem::exists(record))
    throw core::RuntimeFailure("the touch registration recorded no base marker: " + dir);
  run.stop();
  scene.robot_record = scene.dir + "/robot_base_marker.json";
  std::filesystem::copy_file(record, scene.robot_record,
                             std::filesystem::copy_options::overwrite_existing);
}

WholeRun::WholeRun(const WholeRunScene& scene, const std::string& dir, int domain,
                   const WholeRunOptions& o)
    : exe_(core::self_executable()), dir_(dir), domain_(std::to_string(domain)), box_(scene.box) {
  std::filesystem::create_directories(dir);
  std::filesystem::remove(dir + "/ndi0");  // a link left by an earlier run in this folder
  ur5_.emplace(std::vector<std::string>{exe_, "sim", "ur5", "--volume", scene.volume, "--world",
                                        scene.world, "--start-running", "--port-base", "0"},
               dir + "/sim_ur5.log");
  const auto ports = wait_json(dir + "/sim_ur5.log", "rtde_port", 30s);
  if (!ports) {
    error_ = "the UR5 simulator did not start (" + dir + "/sim_ur5.log)";
    return;
  }
  // The NDI simulator's camera sees the arm: it reads the UR5 simulator's real-time stream.
  ndi_.emplace(std::vector<std::string>{exe_, "sim", "ndi", "--scene", scene.ndi_scene, "--link",
                                        dir + "/ndi0", "--world", scene.world, "--robot-rt-port",
                                        std::to_string((*ports)["rt_port"].get<int>())},
               dir + "/sim_ndi.log");
  for (int i = 0; i < 100 && !std::filesystem::exists(dir + "/ndi0"); ++i)
    std::this_thread::sleep_for(50ms);
  if (!std::filesystem::exists(dir + "/ndi0")) {
    error_ = "the NDI simulator did not start (" + dir + "/sim_ndi.log)";
    return;
  }
  // The robot's registration: from the lab's record (a copy: the component may rewrite it), or,
  // without one, this run's touches (register_robot()) write it here.
  const std::string record = dir + "/robot_base_marker.json";
  if (!scene.robot_record.empty())
    std::filesystem::copy_file(scene.robot_record, record,
                               std::filesystem::copy_options::overwrite_existing);
  const bool rtde = o.ur_interface == "rtde";
  const std::string dash = std::to_string((*ports)["dashboard_port"].get<int>());
  const std::vector<std::string> sets = {
      "volume.path=" + scene.volume,
      "ur5.interface=" + o.ur_interface,
      "ur5.rtde_port=" + std::to_string((*ports)["rtde_port"].get<int>()),
      "ur5.rt_port=" + std::to_string((*ports)["rt_port"].get<int>()),
      "ur5.script_port=" + std::to_string((*ports)[rtde ? "secondary_port" : "rt_port"].get<int>()),
      "ur5.dashboard_port=" + dash,
      "monitor.dashboard_port=" + dash,
      "monitor_backup.dashboard_port=" + dash,
      "tracker.device=" + dir + "/ndi0",
      "registration.robot_base_file=" + record};
  const std::vector<std::string> names =
      o.split ? std::vector<std::string>{"volume", "roi",     "sampler", "registration",  "planner",
                                         "ur5",    "tracker", "monitor", "monitor_backup"}
              : std::vector<std::string>{"bench"};
  for (const auto& name : names) {
    std::vector<std::string> argv = {
        exe_,       "run",   std::string(LAMINA_SOURCE_DIR) + "/apps/compositions/bench.yaml",
        "--domain", domain_, "--log-level",
        "info"};
    if (o.split) argv.insert(argv.end(), {"--only", name});
    if (!o.split && !o.record.empty()) argv.insert(argv.end(), {"--record", o.record});
    for (const auto& s : sets) argv.insert(argv.end(), {"--set", s});
    components_.emplace_back(name, core::ChildProcess(argv, dir + "/" + name + ".log"));
  }
}

WholeRun::~WholeRun() { stop(); }

int WholeRun::tool(std::vector<std::string> args, const std::string& log,
                   std::chrono::milliseconds timeout) {
  args.insert(args.begin(), exe_);
  args.insert(args.end(), {"--domain", domain_});
  return run_to_end(args, dir_ + "/" + log, timeout);
}

int WholeRun::calibrate_probe() {
  return tool({"operator", "calibrate", "M_P", "--duration", "6", "--quiet"},
              "probe_calibration.log", 90s);
}

int WholeRun::register_robot() {
  return tool({"operator", "register-robot", "--rearm", "2", "--timeout", "60"},
              "robot_registration.log", 240s);
}

int WholeRun::wait_registered() {
  const auto until = Clock::now() + 60s;
  while (Clock::now() < until) {
    tool({"echo", "lamina/registration/result", "--type", "lamina::Registration", "--qos",
          "latched", "--count", "1", "--timeout", "5"},
         "registration_echo.jsonl", 30s);
    const auto r = wait_json(dir_ + "/registration_echo.jsonl", "registration_id", 100ms);
    if (r && r->value("valid", false)) return 0;
    std::this_thread::sleep_for(200ms);
  }
  return 1;
}

int WholeRun::send_box() {
  return tool({"operator", "box", box_, "--revision", "1", "--timeout", "90"}, "operator_box.log",
              120s);
}

std::string WholeRun::wait_plan_hash() {
  if (tool({"echo", "lamina/planner/path", "--type", "lamina::GrindingPath", "--qos", "latched",
            "--count", "1", "--timeout", "90"},
           "path.jsonl", 120s) != 0)
    return "";
  const auto p = wait_json(dir_ + "/path.jsonl", "plan_hash", 1s);
  if (!p || !(*p)["verified"].get<bool>()) return "";
  return (*p)["plan_hash"].get<std::string>();
}

int WholeRun::rearm() {
  return tool({"operator", "rearm", "--monitors", "2", "--timeout", "30"}, "rearm.log", 60s);
}

int WholeRun::execute(const std::string& plan_hash) {
  return tool({"operator", "execute", "--plan-hash", plan_hash, "--timeout", "120", "--status-out",
               dir_ + "/status.json"},
              "execute.log", 300s);
}

std::string WholeRun::first_stop_after_armed() const {
  std::string all;
  for (const auto& [name, c] : components_) all += read_text(c.log_path());
  std::istringstream in(all);
  std::string line, found;
  bool armed = false;
  // The logs of several processes are concatenated, not interleaved: "after armed" holds
  // within each monitor's own lines, which is what matters here.
  while (std::getline(in, line)) {
    if (line.find("[monitor") == std::string::npos) continue;
    if (line.find("ARMED by operator") != std::string::npos) {
      armed = true;
      found.clear();
      continue;
    }
    if (armed && found.empty() && line.find("] STOP") != std::string::npos)
      found = line.substr(line.find("STOP"), 200);
  }
  return found;
}

void WholeRun::restore_bone() {
  if (ur5_) ::kill(ur5_->pid(), SIGHUP);
}

std::vector<std::pair<std::string, pid_t>> WholeRun::processes() const {
  std::vector<std::pair<std::string, pid_t>> out;
  if (ur5_) out.emplace_back("sim ur5", ur5_->pid());
  if (ndi_) out.emplace_back("sim ndi", ndi_->pid());
  for (const auto& [name, c] : components_) out.emplace_back(name, c.pid());
  return out;
}

void WholeRun::stop() {
  if (stopped_) return;
  stopped_ = true;
  for (auto& [name, c] : components_) c.terminate();
  for (auto& [name, c] : components_) c.wait(15s);
  if (ndi_) {
    ndi_->terminate();
    ndi_->wait(5s);
  }
  if (ur5_) {
    ur5_->terminate();
    ur5_->wait(10s);
  }
}

}  // namespace lamina::bench
