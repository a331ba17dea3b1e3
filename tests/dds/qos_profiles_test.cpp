// Each QoS profile shows its defining behaviour over real Fast DDS on loopback.
#include <gtest/gtest.h>

#include <iostream>
#include <thread>

#include "lamina/core/host.hpp"
#include "process.hpp"
#include "probe.hpp"
#include "registrationPubSubTypes.h"
#include "robotPubSubTypes.h"
#include "safetyPubSubTypes.h"
#include "test_components.hpp"

using namespace std::chrono_literals;
using lamina::core::ComponentRegistry;
using lamina::core::ComponentSpec;
using lamina::core::Host;
using lamina::core::HostOptions;
using lamina::testing::Collector;
using lamina::testing::Source;

namespace {

ComponentRegistry make_registry() {
  ComponentRegistry r;
  r.add("latched_source", "", [](lamina::core::ComponentContext ctx) {
    return std::make_unique<Source<lamina::RegistrationPubSubType>>(std::move(ctx), [](uint64_t) {
      return lamina::probe::expected_latched();
    });
  });
  r.add("telemetry_source", "", [](lamina::core::ComponentContext ctx) {
    return std::make_unique<Source<lamina::RobotStatePubSubType>>(std::move(ctx), lamina::probe::expected_state);
  });
  r.add<Collector<lamina::RegistrationPubSubType>>("registration_collector", "");
  r.add<Collector<lamina::RobotStatePubSubType>>("state_collector", "");
  r.add<Collector<lamina::StopCommandPubSubType>>("stop_collector", "");
  return r;
}

HostOptions options(int domain, const std::string& name) {
  HostOptions o;
  o.domain_id = domain;
  o.participant_name = name;
  o.heartbeats = false;
  return o;
}

ComponentSpec spec(const std::string& name, const std::string& type, const std::string& yaml) {
  return ComponentSpec{name, type, YAML::Load(yaml)};
}

template <class C>
C& add(Host& host, const ComponentRegistry& r, const ComponentSpec& s) {
  auto* c = dynamic_cast<C*>(&host.add(r, s));
  if (!c) throw std::runtime_error("wrong component type");
  return *c;
}

}  // namespace

TEST(QosProfiles, LatchedSampleReachesAReaderThatJoinsLate) {
  const auto registry = make_registry();
  const int domain = lamina::testing::test_domain("latched");
  const std::string topic = "lamina/test/latched_" + std::to_string(domain);

  Host writer_host(options(domain, "writer"));
  auto& source = add<Source<lamina::RegistrationPubSubType>>(
      writer_host, registry, spec("src", "latched_source", "{topic: " + topic + ", profile: latched, count: 1}"));
  writer_host.configure_all();
  writer_host.start_all();
  const auto until = std::chrono::steady_clock::now() + 5s;
  while (source.sent == 0 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(1ms);
  ASSERT_EQ(source.sent, 1u);

  // The readers' process starts only after the sample was written.
  Host reader_host(options(domain, "reader"));
  auto& late = add<Collector<lamina::RegistrationPubSubType>>(
      reader_host, registry, spec("late", "registration_collector", "{topic: " + topic + ", profile: latched}"));
  auto& volatile_reader = add<Collector<lamina::RegistrationPubSubType>>(
      reader_host, registry, spec("volatile", "registration_collector", "{topic: " + topic + ", profile: command}"));
  reader_host.configure_all();
  reader_host.start_all();

  ASSERT_TRUE(late.wait_until([&] { return !late.samples.empty(); }, 10s)) << "late joiner got no latched sample";
  {
    std::lock_guard<std::mutex> lock(late.mutex());
    EXPECT_EQ(late.samples.front().registration_id().to_string(), "probe-latched");
    EXPECT_EQ(late.samples.front().T_robot_image().m(), lamina::probe::expected_latched().T_robot_image().m());
  }
  // Control: a volatile reader created at the same moment must not get the old sample.
  std::this_thread::sleep_for(300ms);  // proving absence needs a bounded wait
  std::lock_guard<std::mutex> lock(volatile_reader.mutex());
  EXPECT_TRUE(volatile_reader.samples.empty());
}

TEST(QosProfiles, TelemetryReaderReportsAMissedDeadlineWhenTheStreamStops) {
  const auto registry = make_registry();
  const int domain = lamina::testing::test_domain("deadline");
  const std::string topic = "lamina/test/telemetry_" + std::to_string(domain);

  Host reader_host(options(domain, "reader"));
  auto& reader = add<Collector<lamina::RobotStatePubSubType>>(
      reader_host, registry, spec("reader", "state_collector", "{topic: " + topic + ", profile: telemetry}"));
  reader_host.configure_all();
  reader_host.start_all();

  Host writer_host(options(domain, "writer"));
  auto& source = add<Source<lamina::RobotStatePubSubType>>(
      writer_host, registry,
      spec("src", "telemetry_source", "{topic: " + topic + ", profile: telemetry, count: 100, rate_hz: 200}"));
  writer_host.configure_all();
  writer_host.start_all();

  ASSERT_TRUE(reader.wait_until([&] { return !reader.samples.empty(); }, 10s)) << "no telemetry arrived";
  const auto until = std::chrono::steady_clock::now() + 10s;
  while (source.sent < 100 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(1ms);
  ASSERT_EQ(source.sent, 100u);
  const auto stopped = std::chrono::steady_clock::now();
  uint32_t misses_at_stop = 0;
  {
    std::lock_guard<std::mutex> lock(reader.mutex());
    misses_at_stop = reader.deadline_missed_total;
  }
  // The deadline is 24 ms: within a second of the last sample the reader must have said so.
  ASSERT_TRUE(reader.wait_until([&] { return reader.deadline_missed_total > misses_at_stop; }, 2s));
  const auto seen = std::chrono::steady_clock::now();
  std::cout << "deadline miss reported " << std::chrono::duration<double, std::milli>(seen - stopped).count()
            << " ms after the last sample\n";
  std::lock_guard<std::mutex> lock(reader.mutex());
  EXPECT_GT(reader.samples.size(), 1u);
  EXPECT_LT(std::chrono::duration<double>(seen - stopped).count(), 1.0);
}

// Child mode: a separate process holding a safety-profile writer until it is killed.
int run_child(int argc, char** argv) {
  if (argc < 4) return 2;
  const int domain = std::atoi(argv[2]);
  const std::string topic = argv[3];
  ComponentRegistry r;
  r.add("stop_source", "", [](lamina::core::ComponentContext ctx) {
    return std::make_unique<Source<lamina::StopCommandPubSubType>>(std::move(ctx), [](uint64_t i) {
      lamina::StopCommand s;
      s.channel("monitor");
      s.command_id("child-" + std::to_string(i));
      s.rule("test");
      return s;
    });
  });
  Host host(options(domain, "child"));
  host.add(r, spec("child", "stop_source", "{topic: " + topic + ", profile: safety, count: 1}"));
  host.configure_all();
  host.start_all();
  host.wait_for_shutdown(120s);
  return 0;
}

TEST(QosProfiles, SafetyWriterThatDiesIsSeenNotAliveWithinItsLease) {
  const auto registry = make_registry();
  const int domain = lamina::testing::test_domain("safety");
  const std::string topic = "lamina/test/stop_" + std::to_string(domain);

  Host reader_host(options(domain, "reader"));
  auto& reader = add<Collector<lamina::StopCommandPubSubType>>(
      reader_host, registry, spec("reader", "stop_collector", "{topic: " + topic + ", profile: safety}"));
  reader_host.configure_all();
  reader_host.start_all();

  lamina::testing::ChildProcess child({"/proc/self/exe", "--child", std::to_string(domain), topic},
                                      lamina::testing::temp_dir("safety") + "/child.log");
  ASSERT_TRUE(reader.wait_until([&] { return reader.alive_writers == 1 && !reader.samples.empty(); }, 15s))
      << "safety writer never seen alive: " << child.log();
  std::this_thread::sleep_for(300ms);  // let liveliness run in steady state for a while
  {
    std::lock_guard<std::mutex> lock(reader.mutex());
    ASSERT_EQ(reader.alive_writers, 1) << "liveliness flapped while the writer was healthy";
  }
  const auto killed = std::chrono::steady_clock::now();
  child.kill_hard();
  ASSERT_TRUE(reader.wait_until([&] { return reader.alive_writers == 0 && reader.not_alive_writers == 1; }, 5s))
      << "a killed safety writer was never reported not alive";
  std::lock_guard<std::mutex> lock(reader.mutex());
  const double ms = std::chrono::duration<double, std::milli>(reader.lost_at - killed).count();
  std::cout << "safety writer killed -9: not alive after " << ms << " ms (lease 250 ms)\n";
  // Lease 250 ms; the event itself travels through the listener and the component's thread.
  EXPECT_LT(ms, 250.0 + 150.0);
}
