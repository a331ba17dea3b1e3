// The same composition composed in one process and split into one process per component:
// the same data arrives, with the same values. Real `lamina` binaries, real DDS on loopback.
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "probe.hpp"
#include "process.hpp"

using namespace std::chrono_literals;
using lamina::testing::ChildProcess;

namespace {
const std::string kComposition = std::string(LAMINA_SOURCE_DIR) + "/apps/compositions/probe.yaml";

std::vector<std::string> lamina_run(int domain, const std::string& prefix,
                                    std::vector<std::string> extra) {
  std::vector<std::string> args = {
      LAMINA_EXE, "run", kComposition, "--domain", std::to_string(domain), "--log-level", "warn"};
  for (auto& e : extra) args.push_back(std::move(e));
  (void)prefix;
  return args;
}

nlohmann::json summary(const std::string& path) {
  return nlohmann::json::parse(lamina::testing::read_file(path));
}
}  // namespace

TEST(Deployment, ComposedAndSplitRunsDeliverTheSameValues) {
  const auto dir = lamina::testing::temp_dir("deploy");
  const int domain = lamina::testing::test_domain("deploy");
  const std::string prefix = "lamina/test/probe_" + std::to_string(domain);
  const std::vector<std::string> topics = {"--set", "source.topic_prefix=" + prefix, "--set",
                                           "sink.topic_prefix=" + prefix};

  // Composed: both components in one process.
  auto composed_args = lamina_run(domain, prefix, topics);
  composed_args.insert(composed_args.end(), {"--set", "sink.summary=" + dir + "/composed.json"});
  ChildProcess composed(composed_args, dir + "/composed.log");
  const auto composed_rc = composed.wait(60s);
  ASSERT_TRUE(composed_rc.has_value()) << "composed run hung: " << composed.log();
  ASSERT_EQ(*composed_rc, 0) << composed.log();

  // Split: one process per component, same file.
  auto sink_args = lamina_run(domain, prefix, {"--only", "sink"});
  sink_args.insert(sink_args.end(), {"--set", "sink.topic_prefix=" + prefix, "--set",
                                     "sink.summary=" + dir + "/split.json"});
  auto source_args = lamina_run(domain, prefix, {"--only", "source"});
  source_args.insert(source_args.end(), {"--set", "source.topic_prefix=" + prefix, "--set",
                                         "source.exit_when_done=true"});
  ChildProcess sink(sink_args, dir + "/sink.log");
  ChildProcess source(source_args, dir + "/source.log");
  const auto sink_rc = sink.wait(60s);
  const auto source_rc = source.wait(30s);
  ASSERT_TRUE(sink_rc.has_value()) << "sink hung: " << sink.log();
  ASSERT_TRUE(source_rc.has_value()) << "source hung: " << source.log();
  EXPECT_EQ(*sink_rc, 0) << sink.log();
  EXPECT_EQ(*source_rc, 0) << source.log();

  const auto a = summary(dir + "/composed.json");
  const auto b = summary(dir + "/split.json");
  EXPECT_TRUE(a.at("ok").get<bool>()) << a.dump();
  EXPECT_TRUE(b.at("ok").get<bool>()) << b.dump();
  EXPECT_EQ(a.at("received"), 500);
  EXPECT_EQ(b.at("received"), 500);
  EXPECT_EQ(a.at("digest"), b.at("digest"));
  EXPECT_EQ(a.at("digest").get<uint64_t>(), lamina::probe::expected_digest(500));
}

TEST(Deployment, UnknownParameterIsAClearErrorNamingIt) {
  const auto dir = lamina::testing::temp_dir("badparam");
  ChildProcess p({LAMINA_EXE, "run", kComposition, "--domain", "3", "--set", "sink.expcet=5"},
                 dir + "/log");
  const auto rc = p.wait(30s);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 2);
  const auto log = p.log();
  EXPECT_NE(log.find("component 'sink' (probe_sink): unknown parameter 'expcet'"),
            std::string::npos)
      << log;
}

TEST(Deployment, OutOfRangeParameterIsAClearErrorNamingIt) {
  const auto dir = lamina::testing::temp_dir("rangeparam");
  ChildProcess p({LAMINA_EXE, "run", kComposition, "--domain", "3", "--set", "source.rate_hz=-5"},
                 dir + "/log");
  const auto rc = p.wait(30s);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 2);
  EXPECT_NE(p.log().find("parameter 'rate_hz' must be a finite number in [0.1, 10000], got -5"),
            std::string::npos)
      << p.log();
}

TEST(Deployment, BrokenCompositionFileIsAClearError) {
  const auto dir = lamina::testing::temp_dir("badfile");
  { std::ofstream(dir + "/bad.yaml") << "components:\n  - name: a\n    type: no_such_type\n"; }
  ChildProcess p({LAMINA_EXE, "run", dir + "/bad.yaml", "--domain", "3"}, dir + "/log");
  const auto rc = p.wait(30s);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 2);
  EXPECT_NE(p.log().find("unknown component type 'no_such_type'"), std::string::npos) << p.log();
}

TEST(Deployment, OnlyWithUnknownNameIsAnError) {
  const auto dir = lamina::testing::temp_dir("badonly");
  ChildProcess p({LAMINA_EXE, "run", kComposition, "--only", "planner"}, dir + "/log");
  const auto rc = p.wait(30s);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 2);
  EXPECT_NE(p.log().find("--only names unknown component 'planner'"), std::string::npos) << p.log();
}
