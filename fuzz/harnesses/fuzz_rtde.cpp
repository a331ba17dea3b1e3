// UR RTDE (port 30004): arbitrary bytes in random-sized reads through the package framer, and
// every package through the parser of its type, on both sides (client and controller) and both
// protocol versions. Documented outcome only: an RtdeError, never a crash.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdlib>

#include "documented.hpp"
#include "lamina/ur5/rtde/rtde.hpp"

using namespace lamina::ur5;

namespace {

void parse_every_way(const rtde::Package& p) {
  using lamina::fuzz::documented;
  const rtde::Recipe recipe{
      1,
      {"timestamp", "actual_TCP_pose", "robot_mode"},
      {rtde::FieldType::kDouble, rtde::FieldType::kVector6d, rtde::FieldType::kInt32}};
  for (const std::uint16_t protocol : {std::uint16_t{1}, std::uint16_t{2}}) {
    documented<rtde::RtdeError>([&] { rtde::parse_data_package(p, protocol, recipe); });
    documented<rtde::RtdeError>([&] { rtde::parse_setup_reply(p, protocol, recipe.names); });
    documented<rtde::RtdeError>([&] {
      const auto r = rtde::parse_setup_outputs_request(p, protocol);
      // What the simulator would answer must frame as one package again.
      rtde::reply_setup(rtde::PackageType::kSetupOutputs, protocol, 1, r.names, true);
    });
  }
  documented<rtde::RtdeError>([&] { rtde::parse_accepted(p, p.type); });
  documented<rtde::RtdeError>([&] { rtde::parse_urcontrol_version(p); });
  documented<rtde::RtdeError>([&] { rtde::parse_text_message(p); });
  documented<rtde::RtdeError>([&] { rtde::parse_protocol_request(p); });
  documented<rtde::RtdeError>([&] { rtde::parse_setup_inputs_request(p); });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  rtde::PackageReader reader;
  while (in.remaining_bytes() > 0) {
    const auto bytes =
        in.ConsumeBytes<std::uint8_t>(in.ConsumeIntegralInRange<std::size_t>(1, 512));
    reader.feed(bytes.data(), bytes.size());
    try {
      while (const auto p = reader.next()) {
        if (p->payload.size() + 3 > 0xffff) std::abort();  // a package is at most its size field
        parse_every_way(*p);
      }
    } catch (const rtde::RtdeError&) {
      return 0;  // a bad header: the connection is closed, the rest of the stream is not read
    }
  }
  return 0;
}
