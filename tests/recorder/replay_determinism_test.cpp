// The flight recorder end to end (issue 15): a whole bench run recorded from inside the bench
// process, then the planner and both safety monitors re-run on the recording, offline and on
// its time (`lamina replay --through`), twice. The two re-runs must publish the same bytes,
// sample for sample; the re-run plan must be the recorded plan (hash), and the re-run primary
// monitor must report the recorded monitor's stops and end in its state.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "bench_run.hpp"
#include "lamina/recorder/decode.hpp"
#include "lamina/recorder/recording.hpp"
#include "process.hpp"

using namespace std::chrono_literals;
using namespace lamina::testing;
using lamina::recorder::RecordedSample;
using lamina::recorder::RecordingReader;

namespace {

struct Sample {
  std::string topic, writer;
  std::vector<std::uint8_t> cdr;
};

std::vector<Sample> read_all(const std::string& path) {
  RecordingReader r(path);
  std::vector<Sample> out;
  r.for_each({}, [&](const RecordedSample& s) {
    out.push_back({s.topic, s.writer_guid, s.cdr});
    return true;
  });
  EXPECT_TRUE(r.warning().empty()) << r.warning();
  return out;
}

std::vector<nlohmann::json> decoded(const std::string& path, const std::string& topic,
                                    const std::string& type, const std::string& writer = "") {
  RecordingReader r(path);
  std::vector<nlohmann::json> out;
  r.for_each({topic}, [&](const RecordedSample& s) {
    if (!writer.empty() && s.writer_guid != writer) return true;
    auto j = lamina::recorder::sample_json(type, s.cdr);
    EXPECT_TRUE(j.has_value()) << "undecodable " << topic << " sample";
    if (j) out.push_back(*j);
    return true;
  });
  return out;
}

std::vector<std::string> stop_rules(const std::vector<nlohmann::json>& events) {
  std::vector<std::string> rules;
  for (const auto& e : events) {
    if (e["severity"] == "SAFETY_STOP" || e["severity"] == 2)
      rules.push_back(e["rule"].get<std::string>());
  }
  return rules;
}

}  // namespace

TEST(FlightRecorder, ReplayThroughPlannerAndMonitorsIsDeterministicAndGivesTheRecordedPlan) {
  const auto dir = temp_dir("recorder-replay");
  const BenchScene sc = make_bench_scene(dir);
  BenchDeployment dep;
  dep.tag = "recorded";
  dep.record_path = dir + "/run.db";
  dep.save_volume_path = dir + "/after_grinding.nrrd";
  const BenchOutcome run = run_bench(sc, dep);
  ASSERT_EQ(run.execute_rc, 0) << run.state << "\n"
                               << read_file(run.dir + "/execute.log")
                               << read_file(run.dir + "/bench.log");
  ASSERT_FALSE(run.plan_hash.empty());

  const std::string yaml = std::string(LAMINA_SOURCE_DIR) + "/apps/compositions/bench.yaml";
  auto rerun = [&](const std::string& out) {
    std::vector<std::string> a = {
        LAMINA_EXE, "replay",         dir + "/run.db", "--through", "planner",
        "monitor",  "monitor_backup", "--composition", yaml,        "--out",
        out};
    for (const auto& s : run.overrides) a.insert(a.end(), {"--set", s});
    ChildProcess p(a, out + ".log");
    EXPECT_EQ(p.wait(300s).value_or(-1), 0) << p.log();
    return p.log();
  };
  const std::string log_a = rerun(dir + "/rerun_a.db");
  const std::string log_b = rerun(dir + "/rerun_b.db");

  // Bit for bit: the same samples, in the same order, with the same bytes.
  const auto a = read_all(dir + "/rerun_a.db");
  const auto b = read_all(dir + "/rerun_b.db");
  ASSERT_FALSE(a.empty()) << log_a;
  ASSERT_EQ(a.size(), b.size()) << log_a << "\n---\n" << log_b;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].topic, b[i].topic) << "sample " << i;
    ASSERT_EQ(a[i].writer, b[i].writer) << "sample " << i;
    ASSERT_EQ(a[i].cdr, b[i].cdr) << "sample " << i << " on " << a[i].topic
                                  << " differs between two replays";
  }

  // The same plan as the live planner made.
  const auto recorded_paths =
      decoded(dir + "/run.db", "lamina/planner/path", "lamina::GrindingPath");
  const auto replayed_paths =
      decoded(dir + "/rerun_a.db", "lamina/planner/path", "lamina::GrindingPath");
  ASSERT_FALSE(recorded_paths.empty()) << "the recording has no plan";
  ASSERT_FALSE(replayed_paths.empty()) << "the re-run planner made no plan:\n" << log_a;
  EXPECT_EQ(recorded_paths.back()["plan_hash"], run.plan_hash);
  EXPECT_EQ(replayed_paths.back()["plan_hash"], run.plan_hash) << log_a;

  // The primary monitor's stops and final state, as recorded (its events are the ones the
  // readers heard: exclusive ownership).
  const auto recorded_events =
      decoded(dir + "/run.db", "lamina/safety/event", "lamina::SafetyEvent");
  const auto replayed_events =
      decoded(dir + "/rerun_a.db", "lamina/safety/event", "lamina::SafetyEvent", "replay:monitor");
  ASSERT_FALSE(recorded_events.empty());
  ASSERT_FALSE(replayed_events.empty()) << log_a;
  EXPECT_EQ(stop_rules(replayed_events), stop_rules(recorded_events)) << log_a;
  EXPECT_EQ(replayed_events.back()["armed"], recorded_events.back()["armed"]) << log_a;
  // The report from the recording alone (the ground bone rebuilt along the recorded tool path)
  // agrees with the one from the simulator's own ground volume: the tracker is noise-free here,
  // so the registration is the truth to well under the voxel size.
  auto report = [&](const std::string& out, const std::vector<std::string>& extra) {
    std::vector<std::string> argv = {LAMINA_EXE, "report", dir + "/run.db",
                                     "--out",    out,      "--phantom"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    ChildProcess p(argv, out + ".log");
    EXPECT_EQ(p.wait(300s).value_or(-1), 0) << p.log();
    return nlohmann::json::parse(read_file(out + "/report.json"));
  };
  const auto alone = report(dir + "/report_alone", {});
  const auto with_scan = report(dir + "/report_ground", {"--ground", dir + "/after_grinding.nrrd"});
  EXPECT_EQ(alone.at("execution").at("state"), "completed");
  EXPECT_GT(alone.at("margin_mm").at("positions").get<int>(), 100);
  EXPECT_NEAR(alone.at("margin_mm").at("mean").get<double>(),
              with_scan.at("margin_mm").at("mean").get<double>(), 0.05);
  EXPECT_NEAR(alone.at("margin_mm").at("mean").get<double>(), 1.0, 0.3);
  EXPECT_GT(alone.at("force_n").at("samples").get<int>(), 1000);
  EXPECT_LT(alone.at("registration").at("fre_image_tracker_mm").get<double>(), 0.1);
  EXPECT_FALSE(alone.at("safety_events").empty());
  EXPECT_TRUE(alone.at("timings_ms").contains("packet: box -> verified GrindingPath"));
  std::printf(
      "report from the recording alone: margin %.3f +/- %.3f mm; with the simulator's ground "
      "volume: %.3f +/- %.3f mm\n",
      alone.at("margin_mm").at("mean").get<double>(), alone.at("margin_mm").at("sd").get<double>(),
      with_scan.at("margin_mm").at("mean").get<double>(),
      with_scan.at("margin_mm").at("sd").get<double>());

  std::printf(
      "recorded run: %zu safety events, re-run: %zu; plan %s; %zu samples out of each re-run, "
      "identical\n",
      recorded_events.size(), replayed_events.size(), run.plan_hash.c_str(), a.size());
}
