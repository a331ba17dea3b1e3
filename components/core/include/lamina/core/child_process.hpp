// Child processes with a hard timeout: multi-process tests, benchmarks and orchestration
// start the real binaries and judge them by their exit codes, never by bare sleeps.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace lamina::core {

// The path of the running executable (/proc/self/exe resolved): benchmarks and tests that
// re-run themselves in a child process start this. Throws Error when it cannot be read.
std::string self_executable();

class ChildProcess {
 public:
  // Starts argv[0] with the given arguments; stdout/stderr go to `log_path` when not empty.
  ChildProcess(const std::vector<std::string>& argv, const std::string& log_path = "");
  ~ChildProcess();  // a child still running gets SIGTERM, then SIGKILL after 3 s
  ChildProcess(ChildProcess&& other) noexcept;
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // Exit code (128 + signal when killed), or nullopt when still running at the timeout.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  void kill_hard();  // SIGKILL
  void terminate();  // SIGTERM
  pid_t pid() const { return pid_; }
  const std::string& log_path() const { return log_path_; }
  std::string log() const;

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
  std::string log_path_;
};

}  // namespace lamina::core
