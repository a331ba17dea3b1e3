#include "lamina/core/executor.hpp"

#include <string>
#include <vector>

#include "lamina/core/clock.hpp"

#include <atomic>
#include <chrono>
#include <functional>
#include <future>
#include <thread>

#include <gtest/gtest.h>

using namespace std::chrono_literals;
using lamina::core::Executor;

TEST(Executor, RunsPostedTasksInOrderOnItsOwnThread) {
  Executor ex("t");
  std::vector<int> order;
  std::promise<std::thread::id> done;
  ex.post([&] { order.push_back(1); });
  ex.post([&] { order.push_back(2); });
  ex.post([&] { done.set_value(std::this_thread::get_id()); });
  ex.start();
  auto fut = done.get_future();
  ASSERT_EQ(fut.wait_for(5s), std::future_status::ready);
  EXPECT_NE(fut.get(), std::this_thread::get_id());
  ex.stop();
  EXPECT_EQ(order, (std::vector<int>{1, 2}));
}

TEST(Executor, TimerTicksRepeatedly) {
  Executor ex("t");
  std::atomic<int> ticks{0};
  std::promise<void> enough;
  ex.add_timer(2ms, [&] {
    if (++ticks == 5) enough.set_value();
  });
  ex.start();
  ASSERT_EQ(enough.get_future().wait_for(5s), std::future_status::ready);
  ex.stop();
  const int after_stop = ticks.load();
  std::this_thread::sleep_for(20ms);  // proving absence: nothing may tick after stop
  EXPECT_EQ(ticks.load(), after_stop);
}

// A component receiving a volume runs one posted task per chunk, back to back; its heartbeat
// timer must still beat (before, posted tasks always went first and a composed bench run's
// monitors saw roi and volume "silent for 3001 ms" while both were busy). And the other way: a
// timer that is always late (its work longer than its period) must not starve posted work.
TEST(Executor, PostedWorkAndADueTimerTakeTurns) {
  Executor ex("t");
  std::atomic<bool> streaming{true};
  std::atomic<int> tasks{0}, ticks{0};
  std::function<void()> chunk = [&] {
    ++tasks;
    std::this_thread::sleep_for(1ms);
    if (streaming) ex.post(chunk);  // the next chunk is already waiting
  };
  ex.post(chunk);
  ex.add_timer(20ms, [&] { ++ticks; });
  ex.start();
  std::this_thread::sleep_for(400ms);
  const int ticks_while_streaming = ticks.load();
  streaming = false;
  ex.stop();
  // 400 ms at a 20 ms period: 20 ticks on an idle thread; this VM stalls up to ~130 ms.
  EXPECT_GE(ticks_while_streaming, 10);
  EXPECT_GT(tasks.load(), 100);

  Executor slow("slow");
  std::atomic<int> slow_ticks{0};
  std::promise<void> posted_ran;
  slow.add_timer(1ms, [&] {
    ++slow_ticks;
    std::this_thread::sleep_for(3ms);  // always late: due again when it returns
  });
  slow.start();
  std::this_thread::sleep_for(20ms);
  slow.post([&] { posted_ran.set_value(); });
  EXPECT_EQ(posted_ran.get_future().wait_for(2s), std::future_status::ready);
  slow.stop();
  EXPECT_GT(slow_ticks.load(), 3);
}

TEST(Executor, ThrowingTaskIsReportedAndLoopContinues) {
  Executor ex("t");
  std::promise<std::string> error;
  std::promise<void> next;
  ex.set_error_handler([&](const std::string& what) { error.set_value(what); });
  ex.post([] { throw std::runtime_error("boom"); });
  ex.post([&] { next.set_value(); });
  ex.start();
  auto e = error.get_future();
  ASSERT_EQ(e.wait_for(5s), std::future_status::ready);
  EXPECT_EQ(e.get(), "boom");
  EXPECT_EQ(next.get_future().wait_for(5s), std::future_status::ready);
}

TEST(Executor, StopIsIdempotentAndPostAfterStopIsDropped) {
  Executor ex("t");
  ex.start();
  ex.stop();
  ex.stop();
  bool ran = false;
  ex.post([&] { ran = true; });
  EXPECT_FALSE(ran);
  EXPECT_FALSE(ex.running());
}

// Manual mode (deterministic replay): no thread; run_until() runs posted tasks and the timers
// due by the given time, in time order, on a grid that starts at the first run_until().
TEST(Executor, ManualModeRunsTimersInTimeOrderOnTheGivenTime) {
  using lamina::core::Executor;
  Executor ex("manual");
  std::vector<std::string> log;
  ex.add_timer(std::chrono::milliseconds(10), [&] { log.push_back("a"); });
  ex.add_timer(std::chrono::milliseconds(25), [&] { log.push_back("b"); });
  ex.set_manual(true);
  ex.start();
  const Executor::Clock::time_point t0{std::chrono::seconds(100)};
  ex.post([&] { log.push_back("task"); });
  ex.run_until(t0);
  EXPECT_EQ(log, std::vector<std::string>{"task"}) << "no timer is due at the grid's start";
  EXPECT_EQ(ex.next_deadline(), t0 + std::chrono::milliseconds(10));
  ex.run_until(t0 + std::chrono::milliseconds(50));
  // a at 10, 20, b at 25, a at 30, 40; at 50 both are due and the timer added first goes first.
  EXPECT_EQ(log, (std::vector<std::string>{"task", "a", "a", "b", "a", "a", "a", "b"}));
}

TEST(Clock, AnInstalledVirtualClockIsTheProcessTime) {
  lamina::core::VirtualClock v;
  v.monotonic_ns = 42;
  v.realtime_ns = 1700000000000000000LL;
  lamina::core::install_virtual_clock(&v);
  EXPECT_EQ(lamina::core::monotonic_ns(), 42);
  EXPECT_EQ(lamina::core::realtime_ns(), 1700000000000000000LL);
  v.monotonic_ns = 43;
  EXPECT_EQ(lamina::core::monotonic_ns(), 43);
  lamina::core::install_virtual_clock(nullptr);
  EXPECT_GT(lamina::core::monotonic_ns(), 1000);
}
