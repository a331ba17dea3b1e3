#include "lamina/core/tick_lateness.hpp"

#include <algorithm>
#include <cstdio>

#include "lamina/core/errors.hpp"

namespace lamina::core {

TickLateness::TickLateness(std::int64_t period_ns) : period_ns_(period_ns) {
  if (period_ns <= 0) throw InvalidArgument("TickLateness: the period must be > 0 ns");
}

void TickLateness::tick(std::int64_t now_ns) {
  if (last_ns_ >= 0) {
    // A tick early (a timer catching up after a late one) is not late.
    const std::int64_t late_us = std::max<std::int64_t>(0, now_ns - last_ns_ - period_ns_) / 1000;
    std::size_t b = 0;
    while (b < kEdgesUs.size() && late_us > kEdgesUs[b]) ++b;
    ++counts_[b];
    ++ticks_;
    max_us_ = std::max(max_us_, late_us);
  }
  last_ns_ = now_ns;
}

std::int64_t TickLateness::quantile_upper_us(double q) const {
  if (ticks_ == 0) return -1;
  const double wanted = q * static_cast<double>(ticks_);
  std::uint64_t below = 0;
  for (std::size_t b = 0; b < kEdgesUs.size(); ++b) {
    below += counts_[b];
    if (static_cast<double>(below) >= wanted) return std::min(kEdgesUs[b], max_us_);
  }
  return max_us_;
}

std::string TickLateness::summary() const {
  char head[200];
  std::snprintf(head, sizeof head,
                "%llu ticks of %.3g ms, late p50 <= %lld us, p99 <= %lld us, p99.9 <= %lld us, "
                "max %lld us;",
                static_cast<unsigned long long>(ticks_), static_cast<double>(period_ns_) * 1e-6,
                static_cast<long long>(quantile_upper_us(0.5)),
                static_cast<long long>(quantile_upper_us(0.99)),
                static_cast<long long>(quantile_upper_us(0.999)), static_cast<long long>(max_us_));
  std::string out = head;
  for (std::size_t b = 0; b <= kEdgesUs.size(); ++b) {
    char item[48];
    if (b < kEdgesUs.size())
      std::snprintf(item, sizeof item, " <=%lldus: %llu", static_cast<long long>(kEdgesUs[b]),
                    static_cast<unsigned long long>(counts_[b]));
    else
      std::snprintf(item, sizeof item, " >%lldus: %llu", static_cast<long long>(kEdgesUs.back()),
                    static_cast<unsigned long long>(counts_[b]));
    out += item;
  }
  return out;
}

}  // namespace lamina::core
