// NDI Combined API replies: the first byte chooses the layer under test, because framing checks
// a CRC that random bytes almost never pass, so the parsers behind it also get raw input.
//   0: the byte stream through ReplyExtractor (framing, CRC, resynchronisation) and every
//      frame it yields through the parser for its kind;
//   1: parse_tx on text   2: parse_bx on bytes   3: parse_phsr on text
// Documented outcome for bad replies: NdiError.
#include <fuzzer/FuzzedDataProvider.h>

#include "documented.hpp"

#include "lamina/ndi_adapter/protocol.hpp"

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

using namespace lamina::ndi;

namespace {
using lamina::fuzz::documented;

void check(const TrackingReply& r) {
  for (const auto& h : r.handles) {
    if (h.state == HandleRecord::State::Valid) {
      // A pose handed on as valid must be numbers: NaN would reach the registration.
      for (double v : h.q_tracker_tool) {
        if (!std::isfinite(v)) std::abort();
      }
      for (double v : h.p_tool_in_tracker_mm) {
        if (!std::isfinite(v)) std::abort();
      }
    }
  }
  (void)r.frame_number();
}

void parse_frame(const ReplyFrame& f) {
  switch (f.kind) {
    case ReplyFrame::Kind::Binary:
      documented<NdiError>([&] { check(parse_bx(f.binary)); });
      break;
    case ReplyFrame::Kind::Data:
      documented<NdiError>([&] { check(parse_tx(f.text)); });
      documented<NdiError>([&] { (void)parse_phsr(f.text); });
      break;
    case ReplyFrame::Kind::Error:
      (void)error_message(f.code);
      break;
    case ReplyFrame::Kind::Warning:
      (void)warning_message(f.code);
      break;
    default:
      break;
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  FuzzedDataProvider in(data + 1, size - 1);
  switch (data[0] % 4) {
    case 0: {
      ReplyExtractor extractor;
      while (in.remaining_bytes() > 0) {
        const auto bytes =
            in.ConsumeBytes<std::uint8_t>(in.ConsumeIntegralInRange<std::size_t>(1, 512));
        extractor.append(bytes.data(), bytes.size());
        while (auto frame = extractor.next()) parse_frame(*frame);
        if (extractor.buffered() > 2 * ReplyExtractor::kMaxAsciiReply + 65536) std::abort();
      }
      break;
    }
    case 1: {
      const std::string text = in.ConsumeRemainingBytesAsString();
      documented<NdiError>([&] { check(parse_tx(text)); });
      break;
    }
    case 2: {
      const std::vector<std::uint8_t> bytes = in.ConsumeRemainingBytes<std::uint8_t>();
      documented<NdiError>([&] { check(parse_bx(bytes)); });
      break;
    }
    default: {
      const std::string text = in.ConsumeRemainingBytesAsString();
      documented<NdiError>([&] { (void)parse_phsr(text); });
      break;
    }
  }
  return 0;
}
