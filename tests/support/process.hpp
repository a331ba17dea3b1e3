// Test support: start real child processes, wait for them with a hard timeout, kill them.
// Multi-process tests pass on the children's exit codes, never on bare sleeps.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace lamina::testing {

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
  void kill_hard();            // SIGKILL
  void terminate();            // SIGTERM
  pid_t pid() const { return pid_; }
  const std::string& log_path() const { return log_path_; }
  std::string log() const;

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
  std::string log_path_;
};

// A DDS domain id for this test process: derived from the pid and a salt, in [1, 200], so
// parallel tests (ctest -j2) do not hear each other.
int test_domain(const std::string& salt);
// A fresh temporary directory for this test.
std::string temp_dir(const std::string& name);
std::string read_file(const std::string& path);

}  // namespace lamina::testing
