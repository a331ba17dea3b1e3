// What an eavesdropper on the wire sees: a planner sends the robot a MotionProgram whose script
// carries a random marker, over UDP on loopback only (profile loopback_udp: shared memory would
// bypass the capture), while a raw socket records the domain's datagrams. In plain DDS the
// marker and the type that discovery announces are in the capture (the control: the capture
// works); with DDS Security (program: encrypted; discovery: encrypted) neither is, though the
// sample arrived.
#include <gtest/gtest.h>

#include <chrono>
#include <random>
#include <string>

#include "lamina/core/host.hpp"
#include "loopback_capture.hpp"
#include "pki.hpp"
#include "planningPubSubTypes.h"
#include "process.hpp"
#include "test_components.hpp"

using namespace std::chrono_literals;
using lamina::core::Host;
using lamina::testing::Collector;
using lamina::testing::Source;

namespace {

constexpr int kSamples = 5;

std::string random_marker() {
  std::random_device rd;
  std::mt19937_64 gen(rd());
  std::string m = "LAMINA-MARKER-";
  const char* hex = "0123456789abcdef";
  for (int i = 0; i < 32; ++i) m += hex[gen() % 16];
  return m;
}

struct Exchange {
  std::string capture;
  std::size_t datagrams = 0;
  std::size_t received = 0;
  bool marker_arrived = false;
};

// Planner -> ur5_adapter on lamina/robot/program, `kSamples` programs, captured on lo.
Exchange run_exchange(const std::string& name, bool secure, const std::string& marker) {
  const int domain = lamina::testing::test_domain(name);
  lamina::core::ComponentRegistry registry;
  registry.add("program_source", "", [marker](lamina::core::ComponentContext ctx) {
    return std::make_unique<Source<lamina::MotionProgramPubSubType>>(
        std::move(ctx), [marker](uint64_t i) {
          lamina::MotionProgram p;
          p.program_id("capture-" + std::to_string(i));
          p.script("def grind():\n  textmsg(\"" + marker + "\")\nend\n");
          return p;
        });
  });
  registry.add<Collector<lamina::MotionProgramPubSubType>>("program_collector", "");
  const auto options = [&](const std::string& role) {
    lamina::core::HostOptions o;
    o.domain_id = domain;
    o.participant_profile = "loopback_udp";
    o.data_sharing = false;
    o.heartbeats = false;
    o.participant_name = role;
    if (secure) o.security = lamina::core::SecurityOptions{lamina::testing::security_dir(), role};
    return o;
  };

  Exchange out;
  lamina::testing::LoopbackCapture capture(domain);
  if (!capture.error().empty()) {
    ADD_FAILURE() << capture.error();
    return out;
  }
  {
    Host reader_host(options("ur5_adapter"));
    auto& reader = dynamic_cast<Collector<lamina::MotionProgramPubSubType>&>(reader_host.add(
        registry,
        {"adapter", "program_collector",
         lamina::core::make_params({{"topic", "lamina/robot/program"}, {"profile", "command"}})}));
    Host writer_host(options("planner"));
    writer_host.add(registry, {"planner", "program_source",
                               lamina::core::make_params({{"topic", "lamina/robot/program"},
                                                          {"profile", "command"},
                                                          {"count", kSamples},
                                                          {"rate_hz", 20.0},
                                                          {"wait_for_readers", 1}})});
    reader_host.configure_all();
    writer_host.configure_all();
    reader_host.start_all();
    writer_host.start_all();
    reader.wait_until([&] { return reader.samples.size() >= static_cast<std::size_t>(kSamples); },
                      20s);
    std::lock_guard<std::mutex> lock(reader.mutex());
    out.received = reader.samples.size();
    out.marker_arrived =
        out.received > 0 && reader.samples.back().script().find(marker) != std::string::npos;
    // Hosts stop here, inside the capture: acknowledgements and goodbyes are on the wire too.
  }
  out.capture = capture.stop();
  out.datagrams = capture.datagrams();
  return out;
}

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

}  // namespace

TEST(SecureCapture, SecureTrafficCarriesNoPayloadBytesOfAKnownSample) {
  const std::string marker = random_marker();

  const Exchange plain = run_exchange("capture-plain", false, marker);
  ASSERT_EQ(plain.received, static_cast<std::size_t>(kSamples));
  ASSERT_GT(plain.datagrams, 0u) << "nothing captured on lo for the domain";
  // The control: without security the capture shows the payload and the discovery data.
  EXPECT_TRUE(contains(plain.capture, marker))
      << "plain DDS: the marker is not in " << plain.datagrams << " datagrams";
  EXPECT_TRUE(contains(plain.capture, "lamina/robot/program"));
  EXPECT_TRUE(contains(plain.capture, "lamina::MotionProgram"));

  const Exchange secure = run_exchange("capture-secure", true, marker);
  ASSERT_EQ(secure.received, static_cast<std::size_t>(kSamples))
      << "the secure exchange did not happen";
  EXPECT_TRUE(secure.marker_arrived) << "the reader did not get the plain text back";
  ASSERT_GT(secure.datagrams, 0u);
  EXPECT_FALSE(contains(secure.capture, marker)) << "the payload is readable on the wire";
  EXPECT_FALSE(contains(secure.capture, marker.substr(0, 20)))
      << "part of the payload is readable on the wire";
  // Discovery is encrypted too: the endpoint announcements' type names do not travel in clear.
  // (Topic names do: in the permissions documents the participants exchange when they
  // authenticate. A grant is signed, not secret.)
  EXPECT_FALSE(contains(secure.capture, "lamina::MotionProgram"));
  // What an eavesdropper does see: the authentication handshake (certificates are public).
  EXPECT_TRUE(contains(secure.capture, "DDS:Auth:PKI-DH"))
      << "no handshake in the capture: was it secure traffic at all?";
}
