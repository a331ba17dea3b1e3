// The lab's robot registration, measured once per world and kept (bench_run.hpp:
// bench_robot_record). A lab registers the robot by touch once, records the marker on the
// robot's base, and on later runs registers from that marker alone; the whole-run tests do the
// same instead of being handed the world's true T_robot_tracker.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "bench_run.hpp"
#include "poll.hpp"
#include "process.hpp"

using namespace std::chrono_literals;

namespace lamina::testing {

namespace {

// FNV-1a, 64 bit: a stable name for a world file's content (std::hash is not stable).
std::string content_key(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char out[17];
  std::snprintf(out, sizeof out, "%016" PRIx64, h);
  return out;
}

// An exclusive lock on `path` for this object's lifetime (released by the kernel if the
// process dies, so a killed test leaves no stale lock).
class FileLock {
 public:
  explicit FileLock(const std::string& path) : fd_(::open(path.c_str(), O_CREAT | O_RDWR, 0644)) {
    if (fd_ < 0 || ::flock(fd_, LOCK_EX) != 0) throw std::runtime_error("cannot lock " + path);
  }
  ~FileLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_;
};

// One whole run with the touches on a scene of its own at the Vicra's noise; the record it
// wrote, checked, copied to `record` (via a temporary: readers never see half a file).
void measure_record(const std::string& dir, const std::string& world_text,
                    const std::string& record) {
  std::filesystem::create_directories(dir);
  BenchSceneOptions o;
  o.tracker_noise_mm = 0.25;  // the lab's tracker, as shipped
  const BenchScene lab = make_bench_scene(dir, o);
  if (read_file(lab.world) != world_text)
    throw std::runtime_error(
        "bench_robot_record: the scene's world.json differs from bench_scene.py's (" + lab.world +
        "): a record is measured on the bench's own world; a changed world needs its own "
        "touch registration (RobotRegistration::Touches)");
  BenchDeployment dep;
  dep.tag = "lab_registration";
  dep.robot_registration = BenchDeployment::RobotRegistration::Touches;
  BenchRun run(lab, dep);
  if (!run.start_simulators()) throw std::runtime_error("bench_robot_record: " + run.logs_tail());
  run.start_components();
  const int rc = run.register_robot_live();
  const std::string written = run.dir() + "/robot_base_marker.json";
  if (rc != 0 || !poll_until([&] { return std::filesystem::exists(written); }, 10s))
    throw std::runtime_error("bench_robot_record: the lab's touch registration failed (rc " +
                             std::to_string(rc) + "):\n" +
                             read_file(run.dir() + "/robot_registration.log") + run.logs_tail());
  const auto registration =
      nlohmann::json::parse(read_file(run.dir() + "/robot_registration.json"));
  if (!registration.value("valid", false))
    throw std::runtime_error("bench_robot_record: registration not valid: " + registration.dump());
  std::filesystem::copy_file(
      run.dir() + "/robot_registration.json",
      std::filesystem::path(record).parent_path() / "robot_registration.json",
      std::filesystem::copy_options::overwrite_existing);
  const std::string partial = record + ".partial";
  std::filesystem::copy_file(written, partial, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::rename(partial, record);
}

}  // namespace

std::string bench_robot_record(const BenchScene& scene, bool measure_again) {
  const std::string world_text = read_file(scene.world);
  if (world_text.empty()) throw std::runtime_error("bench_robot_record: no " + scene.world);
  const std::filesystem::path dir =
      std::filesystem::path(LAMINA_BENCH_RECORD_DIR) / content_key(world_text);
  std::filesystem::create_directories(dir);
  const std::string record = (dir / "robot_base_marker.json").string();
  FileLock lock((dir / "lock").string());
  if (measure_again) std::filesystem::remove(record);
  if (!std::filesystem::exists(record)) {
    std::filesystem::remove_all(dir / "lab");
    measure_record((dir / "lab").string(), world_text, record);
  }
  return record;
}

}  // namespace lamina::testing
