// UR dashboard server (port 29999) replies as the adapter and the safety monitor read them:
// line framing over arbitrary reads, then the robotmode / safetymode / running parsers.
#include <fuzzer/FuzzedDataProvider.h>

#include "lamina/ur5/comm/line_framer.hpp"
#include "lamina/ur5/dashboard/dashboard_client.hpp"

#include <cstdlib>
#include <string>

using namespace lamina::ur5;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  comm::LineFramer lines;
  while (in.remaining_bytes() > 0) {
    const std::string chunk = in.ConsumeRandomLengthString(4096);
    if (!lines.append(chunk)) continue;  // overlong: the caller drops the connection
    while (auto line = lines.next()) {
      if (line->find('\n') != std::string::npos) std::abort();
      const auto robot = dashboard::parse_robot_mode_reply(*line);
      if (robot && (*robot < -1 || *robot > 8)) std::abort();
      const auto safety = dashboard::parse_safety_mode_reply(*line);
      if (safety && (*safety < 1 || *safety > 13)) std::abort();
      (void)dashboard::parse_running_reply(*line);
    }
    if (lines.buffered() > comm::LineFramer::kMaxLineBytes) std::abort();
  }
  return 0;
}
