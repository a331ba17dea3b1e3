// UR real-time interface (port 30003): the stream framer and the packet decoder on arbitrary
// bytes, cut into arbitrary TCP reads. Documented outcomes only: a DecodeError, never a crash.
#include <fuzzer/FuzzedDataProvider.h>

#include "lamina/ur5/comm/stream_framer.hpp"
#include "lamina/ur5/rt/rt_packet.hpp"

#include <cmath>
#include <cstdlib>

using namespace lamina::ur5;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The whole input as one message: the decoder alone.
  rt::RtState state;
  if (rt::decode(data, size, state) == rt::DecodeError::kNone) {
    // What the decoder accepted is what the adapter publishes: sizes and modes in range.
    if (state.message_size != size) std::abort();
  }
  // The same bytes as a stream in random-sized reads, the way the adapter reads its socket.
  FuzzedDataProvider in(data, size);
  comm::StreamFramer framer(rt::kMinCb3Size, rt::kMaxPlausibleSize);
  while (in.remaining_bytes() > 0) {
    const std::size_t chunk = in.ConsumeIntegralInRange<std::size_t>(1, 2048);
    const auto bytes = in.ConsumeBytes<std::uint8_t>(chunk);
    framer.feed(bytes.data(), bytes.size());
    const std::uint8_t* message = nullptr;
    std::size_t message_size = 0;
    while (framer.next(message, message_size)) {
      if (message_size < rt::kMinCb3Size || message_size > rt::kMaxPlausibleSize) std::abort();
      if (rt::decode(message, message_size, state) == rt::DecodeError::kNone) {
        framer.accept_last();
      } else {
        framer.reject_last();
      }
    }
  }
  return 0;
}
