// TickLateness: each tick's lateness against its period, in the histogram's buckets.
#include <gtest/gtest.h>

#include "lamina/core/errors.hpp"
#include "lamina/core/tick_lateness.hpp"

using lamina::core::TickLateness;

namespace {
constexpr std::int64_t kMs = 1000000;
}

TEST(TickLateness, CountsEachTicksLatenessInItsBucketAndKeepsTheMax) {
  TickLateness t(1 * kMs);
  std::int64_t now = 10 * kMs;
  t.tick(now);  // the first tick only starts the count
  EXPECT_EQ(t.ticks(), 0u);
  EXPECT_EQ(t.quantile_upper_us(0.5), -1);
  for (int i = 0; i < 98; ++i) t.tick(now += kMs + 20000);  // 20 us late
  t.tick(now += kMs + 3 * kMs);                             // 3 ms late
  t.tick(now += kMs / 2);                                   // early: catching up, 0 late
  EXPECT_EQ(t.ticks(), 100u);
  EXPECT_EQ(t.counts()[0], 99u);  // <= 50 us
  EXPECT_EQ(t.counts()[6], 1u);   // (2, 5] ms
  EXPECT_EQ(t.max_us(), 3000);
  EXPECT_EQ(t.quantile_upper_us(0.5), 50);
  EXPECT_EQ(t.quantile_upper_us(0.99), 50);
  EXPECT_EQ(t.quantile_upper_us(1.0), 3000);  // the max, not the bucket's 5 ms edge
  const std::string s = t.summary();
  EXPECT_NE(s.find("100 ticks of 1 ms"), std::string::npos) << s;
  EXPECT_NE(s.find("max 3000 us"), std::string::npos) << s;
  EXPECT_NE(s.find("<=5000us: 1"), std::string::npos) << s;
}

TEST(TickLateness, AStallBeyondTheLastEdgeIsCountedAboveIt) {
  TickLateness t(1 * kMs);
  t.tick(0);
  t.tick(600 * kMs);
  EXPECT_EQ(t.counts().back(), 1u);
  EXPECT_EQ(t.max_us(), 599000);
  EXPECT_EQ(t.quantile_upper_us(0.5), 599000);
  EXPECT_NE(t.summary().find(">400000us: 1"), std::string::npos) << t.summary();
}

TEST(TickLateness, RefusesANonPositivePeriod) {
  EXPECT_THROW(TickLateness(0), lamina::core::InvalidArgument);
}
