// `lamina topics` and `lamina echo` against a running composition.
#include <gtest/gtest.h>

#include <sstream>

#include <nlohmann/json.hpp>

#include "lamina_types_json.hpp"
#include "probe.hpp"
#include "process.hpp"

using namespace std::chrono_literals;
using lamina::testing::ChildProcess;

namespace {
const std::string kComposition = std::string(LAMINA_SOURCE_DIR) + "/apps/compositions/probe.yaml";

std::vector<nlohmann::json> json_lines(const std::string& text) {
  std::vector<nlohmann::json> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.front() == '{') out.push_back(nlohmann::json::parse(line));
  }
  return out;
}

// A probe composition that keeps publishing until killed.
ChildProcess endless_probe(int domain, const std::string& prefix, const std::string& dir) {
  return ChildProcess({LAMINA_EXE, "run", kComposition, "--domain", std::to_string(domain), "--set",
                       "source.topic_prefix=" + prefix, "--set", "sink.topic_prefix=" + prefix,
                       "--set", "source.count=0", "--set", "sink.expect=10000000", "--set",
                       "source.rate_hz=100", "--duration", "60", "--log-level", "warn"},
                      dir + "/probe.log");
}
}  // namespace

TEST(Tools, EchoPrintsTheSamplesAsJsonWithTheirValues) {
  const auto dir = lamina::testing::temp_dir("echo");
  const int domain = lamina::testing::test_domain("echo");
  const std::string prefix = "lamina/test/echo_" + std::to_string(domain);
  auto probe = endless_probe(domain, prefix, dir);

  ChildProcess echo({LAMINA_EXE, "echo", prefix + "/samples", "--domain", std::to_string(domain),
                     "--count", "3", "--timeout", "30"},
                    dir + "/echo.out");
  const auto rc = echo.wait(40s);
  ASSERT_TRUE(rc.has_value()) << "echo hung";
  ASSERT_EQ(*rc, 0) << echo.log() << probe.log();
  const auto lines = json_lines(echo.log());
  ASSERT_EQ(lines.size(), 3u) << echo.log();
  uint64_t previous = 0;
  for (const auto& j : lines) {
    const uint64_t seq = j.at("header").at("seq").get<uint64_t>();
    EXPECT_GT(seq, previous);
    previous = seq;
    const nlohmann::json want = lamina::probe::expected_state(seq);
    for (const char* field : {"joint_positions_rad", "tcp_position_m", "tcp_force_n",
                              "controller_time_s", "robot_mode"}) {
      EXPECT_EQ(j.at(field), want.at(field)) << field << " of sample " << seq;
    }
    EXPECT_EQ(j.at("header").at("source"), "source");
  }

  // A latched topic is echoed to a late reader too.
  ChildProcess latched({LAMINA_EXE, "echo", prefix + "/latched", "--domain", std::to_string(domain),
                        "--count", "1", "--timeout", "30", "--meta"},
                       dir + "/latched.out");
  ASSERT_EQ(latched.wait(40s).value_or(-1), 0) << latched.log();
  const auto l = json_lines(latched.log());
  ASSERT_EQ(l.size(), 1u);
  EXPECT_EQ(l[0].at("type"), "lamina::Registration");
  EXPECT_EQ(l[0].at("data").at("registration_id"), "probe-latched");

  // With the type given (as a discovery-server client must), the same latched sample arrives
  // through the project's latched reader profile.
  ChildProcess typed(
      {LAMINA_EXE, "echo", prefix + "/latched", "--type", "lamina::Registration", "--qos",
       "latched", "--domain", std::to_string(domain), "--count", "1", "--timeout", "30"},
      dir + "/typed.out");
  ASSERT_EQ(typed.wait(40s).value_or(-1), 0) << typed.log();
  const auto t = json_lines(typed.log());
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0].at("registration_id"), "probe-latched");
}

TEST(Tools, EchoWithAnUnknownTypeOrQosIsBadInput) {
  const auto dir = lamina::testing::temp_dir("echo-bad-type");
  ChildProcess type({LAMINA_EXE, "echo", "lamina/x", "--type", "lamina::NoSuchType", "--domain",
                     "5", "--timeout", "1"},
                    dir + "/type");
  EXPECT_EQ(type.wait(30s).value_or(-1), 2);
  EXPECT_NE(type.log().find("--type 'lamina::NoSuchType' is not a Lamina type"), std::string::npos)
      << type.log();
  ChildProcess qos({LAMINA_EXE, "echo", "lamina/x", "--type", "lamina::RobotState", "--qos", "fast",
                    "--domain", "5", "--timeout", "1"},
                   dir + "/qos");
  EXPECT_EQ(qos.wait(30s).value_or(-1), 2);
  EXPECT_NE(qos.log().find("--qos 'fast' is not a reader profile"), std::string::npos) << qos.log();
}

TEST(Tools, TopicsListsTopicsWithTheirTypes) {
  const auto dir = lamina::testing::temp_dir("topics");
  const int domain = lamina::testing::test_domain("topics");
  const std::string prefix = "lamina/test/topics_" + std::to_string(domain);
  auto probe = endless_probe(domain, prefix, dir);
  // Discovery takes a moment; ask until both probe topics are listed (bounded).
  nlohmann::json seen;
  for (int attempt = 0; attempt < 10; ++attempt) {
    ChildProcess topics(
        {LAMINA_EXE, "topics", "--domain", std::to_string(domain), "--wait", "1.5", "--json"},
        dir + "/topics.out");
    ASSERT_EQ(topics.wait(30s).value_or(-1), 0) << topics.log();
    const auto text = topics.log();
    seen = nlohmann::json::parse(text.substr(text.find('[')));
    int found = 0;
    for (const auto& t : seen) {
      if (t.at("topic") == prefix + "/samples" && t.at("type") == "lamina::RobotState" &&
          t.at("writers") == 1)
        ++found;
      if (t.at("topic") == prefix + "/latched" && t.at("type") == "lamina::Registration" &&
          t.at("durability") == "transient_local")
        ++found;
    }
    if (found == 2) return;
  }
  FAIL() << "probe topics not listed: " << seen.dump();
}

TEST(Tools, EchoOfAnAbsentTopicFailsClearly) {
  const auto dir = lamina::testing::temp_dir("echo-absent");
  ChildProcess echo(
      {LAMINA_EXE, "echo", "lamina/test/nobody_here", "--domain", "5", "--timeout", "1"},
      dir + "/out");
  const auto rc = echo.wait(30s);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 1);
  EXPECT_NE(echo.log().find("no writer on topic 'lamina/test/nobody_here'"), std::string::npos)
      << echo.log();
}
