// Small components used only by the DDS tests: a latched source, a telemetry source and a
// collector that records samples and QoS status events for the test to inspect.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <vector>

#include "lamina/core/component.hpp"

namespace lamina::testing {

template <class Support>
class Collector : public core::Component {
 public:
  using T = typename Support::type;
  explicit Collector(core::ComponentContext ctx) : Component(std::move(ctx)) {
    core::InputEvents events;
    events.on_deadline_missed = [this](uint32_t total) {
      std::lock_guard<std::mutex> lock(m_);
      deadline_missed_total = total;
      cv_.notify_all();
    };
    events.on_matched = [this](int32_t matched) {
      std::lock_guard<std::mutex> lock(m_);
      matched_writers = matched;
      cv_.notify_all();
    };
    events.on_liveliness_changed = [this](int32_t alive, int32_t not_alive) {
      std::lock_guard<std::mutex> lock(m_);
      alive_writers = alive;
      not_alive_writers = not_alive;
      if (alive == 0 && not_alive > 0) lost_at = std::chrono::steady_clock::now();
      cv_.notify_all();
    };
    declare_input<Support>(
        params().template require<std::string>("topic"),
        params().template require<std::string>("profile"),
        [this](const T& s, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m_);
          samples.push_back(s);
          cv_.notify_all();
        },
        {}, events);
  }

  // Waits until pred() holds (checked under the lock) or the timeout passes.
  bool wait_until(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(m_);
    return cv_.wait_for(lock, timeout, pred);
  }
  std::mutex& mutex() { return m_; }

  std::vector<T> samples;
  uint32_t deadline_missed_total = 0;
  int32_t matched_writers = 0;
  int32_t alive_writers = 0;
  int32_t not_alive_writers = 0;
  std::chrono::steady_clock::time_point lost_at{};

 private:
  std::mutex m_;
  std::condition_variable cv_;
};

// Publishes `count` samples made by `make(i)` at `rate_hz` on the given topic and profile.
template <class Support>
class Source : public core::Component {
 public:
  using T = typename Support::type;
  Source(core::ComponentContext ctx, std::function<T(uint64_t)> make)
      : Component(std::move(ctx)), make_(std::move(make)) {
    out_ = &declare_output<Support>(params().template require<std::string>("topic"),
                                    params().template require<std::string>("profile"));
    count_ = static_cast<uint64_t>(params().get_int("count", 1, 1, 1000000));
    rate_hz_ = params().get_double("rate_hz", 100, 0.1, 10000);
    min_readers_ = static_cast<int32_t>(params().get_int("wait_for_readers", 0, 0, 16));
  }
  std::atomic<uint64_t> sent{0};

 protected:
  void on_start() override {
    add_timer(std::chrono::nanoseconds(static_cast<int64_t>(1e9 / rate_hz_)), [this] {
      if (sent >= count_ || out_->matched_readers() < min_readers_) return;
      T s = make_(sent + 1);
      if (out_->publish(s)) ++sent;
    });
  }

 private:
  std::function<T(uint64_t)> make_;
  core::Output<T>* out_ = nullptr;
  uint64_t count_ = 1;
  double rate_hz_ = 100;
  int32_t min_readers_ = 0;
};

}  // namespace lamina::testing
