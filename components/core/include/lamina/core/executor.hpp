// A component's own thread: posted tasks and periodic timers run here, one at a time, so a
// component never sees two of its callbacks at once and never runs on a DDS listener thread.
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace lamina::core {

class Executor {
 public:
  using Clock = std::chrono::steady_clock;
  using Task = std::function<void()>;
  // Called with the exception text when a task throws; the task is dropped, the loop goes on.
  using ErrorHandler = std::function<void(const std::string&)>;

  explicit Executor(std::string name);
  ~Executor();
  Executor(const Executor&) = delete;
  Executor& operator=(const Executor&) = delete;

  void set_error_handler(ErrorHandler handler);
  // Tasks posted before start() are kept and run once the thread starts.
  void post(Task task);
  // Runs `task` every `period` on a fixed grid, first at start() + period. Missed ticks are
  // not caught up: a tick late by a whole period runs once and the grid restarts from then,
  // as a control loop expects. On the thread a due timer and posted tasks take turns, so a
  // stream of posted work (a volume arriving chunk by chunk) cannot starve the timers (the
  // heartbeat among them), nor a late timer the posted work.
  void add_timer(std::chrono::nanoseconds period, Task task);
  void start();
  // Manual mode, for a deterministic replay: start() runs no thread; the replay calls
  // run_until() with the recording's time, which runs the posted tasks and every timer due by
  // then, in time order. Call before start().
  void set_manual(bool manual);
  // Manual mode only: runs posted tasks and the timers due at or before `now`, one at a time,
  // the timers on their grid (no catch-up skipping: virtual time never stalls).
  void run_until(Clock::time_point now);
  // Manual mode only: the earliest timer deadline, or time_point::max() without timers.
  Clock::time_point next_deadline() const;
  // Idempotent; waits for the running task to finish. Pending tasks are dropped.
  void stop() noexcept;
  bool running() const;
  bool in_executor_thread() const;
  const std::string& name() const { return name_; }

 private:
  struct Timer {
    std::chrono::nanoseconds period;
    Clock::time_point next;
    Task task;
  };
  void loop();
  // `live`: the thread's loop (timers and tasks take turns, a late grid restarts); otherwise
  // manual mode (posted tasks first, the grid as it is: a replay's order must not depend on
  // how fast it runs).
  bool run_next(std::unique_lock<std::mutex>& lock, Clock::time_point now, bool live);
  void run_guarded(const Task& task);

  std::string name_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Task> tasks_;
  std::vector<Timer> timers_;
  ErrorHandler on_error_;
  bool started_ = false;
  bool manual_ = false;
  bool grid_started_ = false;   // manual mode: timers placed on the virtual grid
  bool last_ran_task_ = false;  // live: what ran last, so that a due timer and tasks take turns
  Clock::time_point last_manual_now_{};
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace lamina::core
