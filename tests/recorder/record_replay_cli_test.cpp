// `lamina record` / `lamina run --record` / `lamina replay` / `lamina report REC` as a user
// runs them: a recorded probe stream replayed onto another domain arrives with the recorded
// values; bad input is refused with a clear message and exit 2.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "lamina/recorder/recording.hpp"
#include "process.hpp"

using namespace std::chrono_literals;
using namespace lamina::testing;

namespace {
const std::string kProbe = std::string(LAMINA_SOURCE_DIR) + "/apps/compositions/probe.yaml";

std::vector<nlohmann::json> json_lines(const std::string& text) {
  std::vector<nlohmann::json> out;
  std::istringstream is(text);
  for (std::string line; std::getline(is, line);) {
    if (!line.empty() && line[0] == '{') out.push_back(nlohmann::json::parse(line));
  }
  return out;
}
}  // namespace

TEST(FlightRecorderCli, ARecordedStreamReplayedOnAnotherDomainArrivesWithItsValues) {
  const auto dir = temp_dir("recorder-cli");
  const int domain = test_domain("recorder-cli");
  ChildProcess run({LAMINA_EXE, "run", kProbe, "--domain", std::to_string(domain), "--set",
                    "source.count=300", "--set", "sink.expect=300", "--duration", "20", "--record",
                    dir + "/probe.db", "--log-level", "warn"},
                   dir + "/run.log");
  ASSERT_EQ(run.wait(60s).value_or(-1), 0) << run.log();
  std::uint64_t recorded = 0;
  {
    lamina::recorder::RecordingReader r(dir + "/probe.db");
    recorded = r.for_each({"lamina/probe/samples"},
                          [](const lamina::recorder::RecordedSample&) { return true; });
  }
  ASSERT_EQ(recorded, 300u) << run.log();

  const int other = (domain + 7) % 200 + 1;
  ChildProcess echo(
      {LAMINA_EXE, "echo", "lamina/probe/samples", "--type", "lamina::RobotState", "--qos",
       "latched", "--domain", std::to_string(other), "--count", "300", "--timeout", "60"},
      dir + "/echo.jsonl");
  ChildProcess replay({LAMINA_EXE, "replay", dir + "/probe.db", "--domain", std::to_string(other),
                       "--topics", "lamina/probe/*", "--rate", "4", "--start-delay", "1.5"},
                      dir + "/replay.log");
  ASSERT_EQ(replay.wait(60s).value_or(-1), 0) << replay.log();
  ASSERT_EQ(echo.wait(60s).value_or(-1), 0) << echo.log() << replay.log();
  const auto lines = json_lines(echo.log());
  ASSERT_EQ(lines.size(), 300u);
  // The probe's samples carry their sequence in the header: replayed, they are the same ones.
  for (std::size_t i = 0; i < lines.size(); ++i)
    EXPECT_EQ(lines[i]["header"]["seq"].get<std::uint64_t>(), i + 1);
}

TEST(FlightRecorderCli, BadInputIsRefusedClearly) {
  const auto dir = temp_dir("recorder-bad");
  std::ofstream(dir + "/text.db") << "not a recording\n";
  ChildProcess replay({LAMINA_EXE, "replay", dir + "/text.db", "--domain", "5"},
                      dir + "/replay.log");
  EXPECT_EQ(replay.wait(30s).value_or(-1), 2);
  EXPECT_NE(replay.log().find("text.db"), std::string::npos) << replay.log();

  ChildProcess record({LAMINA_EXE, "record", dir + "/text.db", "--domain", "5", "--duration", "1"},
                      dir + "/record.log");
  EXPECT_EQ(record.wait(30s).value_or(-1), 2);
  EXPECT_NE(record.log().find("exists already"), std::string::npos) << record.log();

  // A device adapter cannot be re-run from a recording.
  { lamina::recorder::RecordingWriter w(dir + "/empty.db"); }
  ChildProcess through(
      {LAMINA_EXE, "replay", dir + "/empty.db", "--through", "ur5", "--composition",
       std::string(LAMINA_SOURCE_DIR) + "/apps/compositions/bench.yaml"},
      dir + "/through.log");
  EXPECT_EQ(through.wait(30s).value_or(-1), 2);
  EXPECT_NE(through.log().find("drives a device"), std::string::npos) << through.log();

  // A recording without a plan makes no report, and says what is missing.
  ChildProcess report({LAMINA_EXE, "report", dir + "/empty.db", "--out", dir + "/report"},
                      dir + "/report.log");
  EXPECT_EQ(report.wait(30s).value_or(-1), 1);
  EXPECT_NE(report.log().find("has no complete volume"), std::string::npos) << report.log();
}
