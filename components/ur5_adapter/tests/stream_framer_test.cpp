// TCP keeps no message boundaries: split, coalesced and garbage-laden streams.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "lamina/ur5/comm/stream_framer.hpp"
#include "lamina/ur5/rt/rt_packet.hpp"

namespace rt = lamina::ur5::rt;
using lamina::ur5::comm::StreamFramer;

namespace {
std::vector<std::uint8_t> packet(std::size_t size, double time_s) {
  rt::RtState s;
  s.time_s = time_s;
  s.robot_mode = 7;
  s.safety_mode = 1;
  s.joint_modes = {253, 253, 253, 253, 253, 253};
  s.program_state = 1;
  std::vector<std::uint8_t> out;
  rt::encode(s, size, out);
  return out;
}

// Feeds `stream` in chunks of the given sizes (cycled) and decodes every message.
std::vector<double> run(StreamFramer& f, const std::vector<std::uint8_t>& stream,
                        const std::vector<std::size_t>& chunks) {
  std::vector<double> times;
  std::size_t pos = 0, c = 0;
  while (pos < stream.size()) {
    const std::size_t n = std::min(chunks[c++ % chunks.size()], stream.size() - pos);
    f.feed(stream.data() + pos, n);
    pos += n;
    const std::uint8_t* m;
    std::size_t size;
    while (f.next(m, size)) {
      rt::RtState s;
      if (rt::decode(m, size, s) != rt::DecodeError::kNone) {
        f.reject_last();
        continue;
      }
      f.accept_last();
      times.push_back(s.time_s);
    }
  }
  return times;
}
}  // namespace

TEST(StreamFramer, ReassemblesSplitAndCoalescedMessages) {
  for (std::size_t size : rt::kKnownSizes) {
    std::vector<std::uint8_t> stream;
    for (int i = 0; i < 20; ++i) {
      const auto p = packet(size, 0.002 * i);
      stream.insert(stream.end(), p.begin(), p.end());
    }
    for (const auto& chunks :
         std::vector<std::vector<std::size_t>>{{1}, {3, 1000}, {size}, {2 * size + 5}, {7000}}) {
      StreamFramer f(rt::kMinCb3Size, rt::kMaxPlausibleSize);
      const auto times = run(f, stream, chunks);
      ASSERT_EQ(times.size(), 20u) << size;
      for (int i = 0; i < 20; ++i) EXPECT_DOUBLE_EQ(times[static_cast<std::size_t>(i)], 0.002 * i);
      EXPECT_EQ(f.skipped_bytes(), 0u);
    }
  }
}

TEST(StreamFramer, ResynchronisesAfterGarbageAndCorruptMessages) {
  std::mt19937 rng(7);
  std::vector<std::uint8_t> stream;
  for (int i = 0; i < 30; ++i) {
    auto p = packet(1116, 0.008 * i);
    if (i == 10) std::fill(p.begin() + 4, p.end(), 0xFF);  // size intact, doubles NaN
    stream.insert(stream.end(), p.begin(), p.end());
    if (i == 5 || i == 20) {
      for (int k = 0; k < 333; ++k) stream.push_back(static_cast<std::uint8_t>(rng()));
    }
  }
  StreamFramer f(rt::kMinCb3Size, rt::kMaxPlausibleSize);
  const auto times = run(f, stream, {512});
  // Everything but the corrupt message 10 survives, in order.
  ASSERT_EQ(times.size(), 29u);
  for (std::size_t i = 1; i < times.size(); ++i) EXPECT_GT(times[i], times[i - 1]);
  EXPECT_GE(f.resync_events(), 3u);
  EXPECT_GE(f.skipped_bytes(), 666u);
}

TEST(StreamFramer, ASizeBeyondTheLimitIsGarbageNotAnAllocation) {
  StreamFramer f(rt::kMinCb3Size, rt::kMaxPlausibleSize);
  const std::uint8_t huge[8] = {0x7F, 0xFF, 0xFF, 0xFF, 0, 0, 0, 0};
  f.feed(huge, sizeof huge);
  const std::uint8_t* m;
  std::size_t n;
  EXPECT_FALSE(f.next(m, n));
  EXPECT_GE(f.skipped_bytes(), 5u);
  EXPECT_LT(f.buffered(), 4u);
}
