// How late a periodic loop runs: each tick's lateness against the period it asked for (the time
// since the previous tick minus the period), in a fixed histogram. The safety monitor's 1 ms
// check loop keeps one: its state and marker timeouts are only as good as its own scheduling,
// so the monitor reports it (its log, at stop and every minute) and the false-stop and soak
// benches print it beside their figures. Plain C++, no allocation after construction.
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace lamina::core {

class TickLateness {
 public:
  // Bucket upper edges in microseconds; a last bucket holds everything above the last edge.
  static constexpr std::array<std::int64_t, 12> kEdgesUs = {
      50, 100, 250, 500, 1000, 2000, 5000, 10000, 20000, 50000, 100000, 400000};

  // Throws core::InvalidArgument unless period_ns > 0.
  explicit TickLateness(std::int64_t period_ns);
  // One tick at now_ns (monotonic); the first only starts the count.
  void tick(std::int64_t now_ns);

  std::uint64_t ticks() const { return ticks_; }  // ticks measured (all but the first)
  std::int64_t max_us() const { return max_us_; }
  const std::array<std::uint64_t, kEdgesUs.size() + 1>& counts() const { return counts_; }
  // The smallest bucket edge below which at least fraction q of the ticks fall (us); the
  // histogram's resolution, an upper bound on the true quantile. -1 without ticks; for ticks in
  // the last bucket, max_us().
  std::int64_t quantile_upper_us(double q) const;
  // One line: "N ticks of P ms, late p50 <= a us, p99 <= b us, p99.9 <= c us, max d us;
  // <=50us: n, <=100us: n, ...".
  std::string summary() const;

 private:
  std::int64_t period_ns_;
  std::int64_t last_ns_ = -1;
  std::uint64_t ticks_ = 0;
  std::int64_t max_us_ = 0;
  std::array<std::uint64_t, kEdgesUs.size() + 1> counts_{};
};

}  // namespace lamina::core
