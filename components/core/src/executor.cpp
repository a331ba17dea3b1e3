#include "lamina/core/executor.hpp"

#include <algorithm>
#include <exception>

namespace lamina::core {

Executor::Executor(std::string name) : name_(std::move(name)) {}

Executor::~Executor() { stop(); }

void Executor::set_error_handler(ErrorHandler handler) {
  std::lock_guard<std::mutex> lock(mutex_);
  on_error_ = std::move(handler);
}

void Executor::post(Task task) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) return;
    tasks_.push_back(std::move(task));
  }
  wake_.notify_one();
}

void Executor::add_timer(std::chrono::nanoseconds period, Task task) {
  if (period <= std::chrono::nanoseconds::zero()) period = std::chrono::milliseconds(1);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    timers_.push_back(Timer{period, Clock::now() + period, std::move(task)});
    if (manual_ && grid_started_) timers_.back().next = last_manual_now_ + period;
  }
  wake_.notify_one();
}

void Executor::start() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (started_ || stopping_) return;
  started_ = true;
  if (manual_) return;  // the timers' grid starts at the first run_until()
  const auto now = Clock::now();
  for (auto& t : timers_) t.next = now + t.period;
  thread_ = std::thread([this] { loop(); });
}

void Executor::set_manual(bool manual) {
  std::lock_guard<std::mutex> lock(mutex_);
  manual_ = manual;
}

void Executor::run_until(Clock::time_point now) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (!manual_ || !started_) return;
  if (!grid_started_) {
    grid_started_ = true;
    for (auto& t : timers_) t.next = now + t.period;
  }
  last_manual_now_ = now;
  // Virtual time never stalls, so the grid is kept as it is (no late restart).
  while (!stopping_ && run_next(lock, now, false)) {}
}

Executor::Clock::time_point Executor::next_deadline() const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto next = Clock::time_point::max();
  if (!grid_started_) return next;
  for (const auto& t : timers_) next = std::min(next, t.next);
  return next;
}

void Executor::stop() noexcept {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    tasks_.clear();
  }
  wake_.notify_all();
  if (thread_.joinable() && std::this_thread::get_id() != thread_.get_id()) thread_.join();
}

bool Executor::running() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return started_ && !stopping_;
}

bool Executor::in_executor_thread() const { return std::this_thread::get_id() == thread_.get_id(); }

void Executor::run_guarded(const Task& task) {
  try {
    task();
  } catch (const std::exception& e) {
    ErrorHandler handler;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      handler = on_error_;
    }
    if (handler) handler(e.what());
  } catch (...) {
    ErrorHandler handler;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      handler = on_error_;
    }
    if (handler) handler("unknown exception");
  }
}

// One posted task or the earliest timer due by `now` (live: whichever did not run last time,
// when both wait); false when there was neither. Called and returns with `lock` held; the work
// itself runs unlocked.
bool Executor::run_next(std::unique_lock<std::mutex>& lock, Clock::time_point now, bool live) {
  Timer* due = nullptr;
  for (auto& t : timers_) {
    if (t.next <= now && (!due || t.next < due->next)) due = &t;
  }
  const bool run_task = !tasks_.empty() && (!due || !live || !last_ran_task_);
  Task task;
  if (run_task) {
    task = std::move(tasks_.front());
    tasks_.pop_front();
  } else {
    if (!due) return false;
    task = due->task;  // copy: the timer list may grow while the task runs
    due->next += due->period;
    if (live && due->next <= now)
      due->next = now + due->period;  // late by a whole period: restart the grid
  }
  last_ran_task_ = run_task;
  lock.unlock();
  run_guarded(task);
  lock.lock();
  return true;
}

void Executor::loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopping_) {
    if (run_next(lock, Clock::now(), true)) continue;
    if (timers_.empty()) {
      wake_.wait(lock);
    } else {
      auto next = timers_.front().next;
      for (const auto& t : timers_) next = std::min(next, t.next);
      wake_.wait_until(lock, next);
    }
  }
}

}  // namespace lamina::core
