// DDS Security on real Fast DDS participants (loopback, a domain per test): who may join the
// domain, and which role may write or read which topic (security/roles/*.xml). Every refusal
// is checked beside an allowed case on the same topic, so a test fails if security were off.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>

#include "lamina/core/errors.hpp"
#include "lamina/core/host.hpp"
#include "pki.hpp"
#include "planningPubSubTypes.h"
#include "process.hpp"
#include "robotPubSubTypes.h"
#include "safetyPubSubTypes.h"
#include "test_components.hpp"
#include "volumePubSubTypes.h"

using namespace std::chrono_literals;
using lamina::core::ComponentRegistry;
using lamina::core::ComponentSpec;
using lamina::core::Host;
using lamina::core::HostOptions;
using lamina::core::make_params;
using lamina::testing::Collector;
using lamina::testing::Source;

namespace {

constexpr char kProgramTopic[] = "lamina/robot/program";

ComponentRegistry make_registry() {
  ComponentRegistry r;
  r.add("program_source", "", [](lamina::core::ComponentContext ctx) {
    return std::make_unique<Source<lamina::MotionProgramPubSubType>>(
        std::move(ctx), [](uint64_t i) {
          lamina::MotionProgram p;
          p.program_id("access-test-" + std::to_string(i));
          p.script("def access_test():\nend\n");
          return p;
        });
  });
  r.add("state_source", "", [](lamina::core::ComponentContext ctx) {
    return std::make_unique<Source<lamina::RobotStatePubSubType>>(
        std::move(ctx), [](uint64_t) { return lamina::RobotState(); });
  });
  r.add("stop_source", "", [](lamina::core::ComponentContext ctx) {
    return std::make_unique<Source<lamina::StopCommandPubSubType>>(
        std::move(ctx), [](uint64_t) { return lamina::StopCommand(); });
  });
  r.add<Collector<lamina::MotionProgramPubSubType>>("program_collector", "");
  r.add<Collector<lamina::VolumeChunkPubSubType>>("chunk_collector", "");
  return r;
}

// A participant on `domain`: secure with `role`'s identity from `pki`, or plain when role is empty.
std::unique_ptr<Host> make_host(int domain, const std::string& role,
                                const std::string& pki = lamina::testing::security_dir()) {
  HostOptions o;
  o.domain_id = domain;
  o.participant_name = role.empty() ? "plain" : role;
  o.heartbeats = false;
  if (!role.empty()) o.security = lamina::core::SecurityOptions{pki, role};
  return std::make_unique<Host>(o);
}

ComponentSpec spec(const std::string& name, const std::string& type, const YAML::Node& params) {
  return ComponentSpec{name, type, params};
}

template <class C>
C& add(Host& host, const ComponentRegistry& r, const ComponentSpec& s) {
  auto* c = dynamic_cast<C*>(&host.add(r, s));
  if (!c) throw std::runtime_error("wrong component type");
  return *c;
}

// The message of the DdsError that binding `type` on `topic` as `role` raises; "" when allowed.
std::string refusal(const std::string& role, const std::string& type, const std::string& topic,
                    const std::string& profile) {
  const auto registry = make_registry();
  auto host = make_host(lamina::testing::test_domain("refusal-" + role + type + topic), role);
  try {
    host->add(registry, spec("c", type, make_params({{"topic", topic}, {"profile", profile}})));
  } catch (const lamina::core::DdsError& e) {
    return e.what();
  }
  return "";
}

using ProgramCollector = Collector<lamina::MotionProgramPubSubType>;

// Two readers of the robot's program beside a planner writing it: `outsider` (plain or from
// another CA) and, once it has had time, an insider. The outsider must never match or receive.
void expect_outsider_kept_out(const std::string& name,
                              const std::function<std::unique_ptr<Host>(int)>& make_outsider) {
  const auto registry = make_registry();
  const int domain = lamina::testing::test_domain(name);
  const YAML::Node reader = make_params({{"topic", kProgramTopic}, {"profile", "command"}});

  auto outsider_host = make_outsider(domain);
  auto& outsider = add<ProgramCollector>(*outsider_host, registry,
                                         spec("outsider", "program_collector", reader));
  outsider_host->configure_all();
  outsider_host->start_all();

  auto planner_host = make_host(domain, "planner");
  auto& source =
      add<Source<lamina::MotionProgramPubSubType>>(*planner_host, registry,
                                                   spec("planner", "program_source",
                                                        make_params({{"topic", kProgramTopic},
                                                                     {"profile", "command"},
                                                                     {"count", 20},
                                                                     {"rate_hz", 50.0},
                                                                     {"wait_for_readers", 1}})));
  planner_host->configure_all();
  planner_host->start_all();
  // Discovery on loopback takes well under a second; an outsider that could join would be in.
  std::this_thread::sleep_for(3s);
  EXPECT_EQ(source.sent, 0u) << "the planner's writer matched the outsider";

  auto adapter_host = make_host(domain, "ur5_adapter");
  auto& insider =
      add<ProgramCollector>(*adapter_host, registry, spec("insider", "program_collector", reader));
  adapter_host->configure_all();
  adapter_host->start_all();
  EXPECT_TRUE(insider.wait_until([&] { return insider.samples.size() == 20; }, 20s))
      << "the authenticated ur5_adapter got " << insider.samples.size() << " of 20 programs";
  std::this_thread::sleep_for(500ms);
  std::lock_guard<std::mutex> lock(outsider.mutex());
  EXPECT_EQ(outsider.matched_writers, 0);
  EXPECT_TRUE(outsider.samples.empty())
      << "the outsider received " << outsider.samples.size() << " programs";
}

}  // namespace

TEST(SecureJoin, AnUnauthenticatedParticipantCannotJoin) {
  expect_outsider_kept_out("join-plain", [](int domain) { return make_host(domain, ""); });
}

TEST(SecureJoin, AParticipantWhoseIdentityIsFromAnotherCaCannotJoin) {
  // A complete, valid set made by another scripts/security run: its own CA signed it all.
  const std::string other = lamina::testing::security_dir("other-ca");
  expect_outsider_kept_out("join-other-ca",
                           [other](int domain) { return make_host(domain, "ur5_adapter", other); });
}

TEST(SecurePermissions, OnlyThePlannerAndTheConsoleMayCreateAWriterOnMotionProgram) {
  for (const char* role :
       {"ndi_adapter", "ur5_adapter", "safety_monitor", "volume", "registration"}) {
    const auto why = refusal(role, "program_source", kProgramTopic, "command");
    EXPECT_NE(why.find("security role '" + std::string(role) +
                       "' may not publish 'lamina/robot/program'"),
              std::string::npos)
        << role << ": " << (why.empty() ? "the writer was created" : why);
  }
  for (const char* role : {"planner", "console", "bench"}) {
    EXPECT_EQ(refusal(role, "program_source", kProgramTopic, "command"), "") << role;
  }
}

TEST(SecurePermissions, ARoleWithoutTheRightCannotReadVolumeChunks) {
  for (const char* role : {"ndi_adapter", "ur5_adapter", "safety_monitor", "console"}) {
    const auto why = refusal(role, "chunk_collector", "lamina/volume/chunks", "bulk");
    EXPECT_NE(why.find("may not subscribe 'lamina/volume/chunks'"), std::string::npos)
        << role << ": " << (why.empty() ? "the reader was created" : why);
  }
  for (const char* role : {"roi", "registration", "planner"}) {
    EXPECT_EQ(refusal(role, "chunk_collector", "lamina/volume/chunks", "bulk"), "") << role;
  }
}

TEST(SecurePermissions, OnlyTheUr5AdapterWritesRobotStateOnlyMonitorsAndTheConsoleWriteStops) {
  EXPECT_NE(refusal("planner", "state_source", "lamina/robot/state", "telemetry"), "");
  EXPECT_NE(refusal("safety_monitor", "state_source", "lamina/robot/state", "telemetry"), "");
  EXPECT_EQ(refusal("ur5_adapter", "state_source", "lamina/robot/state", "telemetry"), "");
  EXPECT_NE(refusal("planner", "stop_source", "lamina/safety/stop", "safety"), "");
  EXPECT_NE(refusal("ur5_adapter", "stop_source", "lamina/safety/stop", "safety"), "");
  EXPECT_EQ(refusal("safety_monitor", "stop_source", "lamina/safety/stop", "safety"), "");
  EXPECT_EQ(refusal("console", "stop_source", "lamina/safety/stop", "safety"), "");
}
