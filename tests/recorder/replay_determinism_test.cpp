// The flight recorder end to end (issue 15): a whole bench run recorded from inside the bench
// process, then the planner and both safety monitors re-run on the recording, offline and on
// its time (`lamina replay --through`), twice. The two re-runs must publish the same bytes,
// sample for sample; the re-run plan must be the recorded plan (hash), and the re-run primary
// monitor must report the recorded monitor's stops and end in its state.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/QR>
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
  // The report from the recording alone (the ground bone rebuilt along the recorded tool path,
  // in the image through the run's own registration) against the one from the simulator's own
  // ground volume (the truth): they differ by how much deeper the true ball went than the system
  // believed, along N_d, at the target: the chain's error along up plus the bit's along its
  // axis (the tool points down, -up). Computed here from the recording and the truth, afterwards.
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
  // The margin the system believes in (its registration and its bit) and the true one differ by
  // where the true ball went: displaced from the believed by d (image frame, at the target), the
  // cut floor lies d.up higher and follows the lower surface shifted across by d_lat, so the true
  // margin is M + d.up - g.d_lat (g: the lower surface's mean slope over the box, fitted to the
  // sampler's lower points). alone - ground = g.d_lat - d.up, computed here afterwards from the
  // recording (registration, path, pairs, the tool's orientation while cutting) and the truth.
  const auto& path = recorded_paths.back();
  const auto registrations =
      decoded(dir + "/run.db", "lamina/registration/result", "lamina::Registration");
  const nlohmann::json* used = nullptr;
  for (const auto& r : registrations)
    if (r.at("registration_id") == path.at("registration_id")) used = &r;
  ASSERT_NE(used, nullptr) << "the plan's registration is not in the recording";
  const auto pairs = decoded(dir + "/run.db", "lamina/sampler/pairs", "lamina::SurfacePairs");
  ASSERT_FALSE(pairs.empty());
  const nlohmann::json* cutting = nullptr;
  const auto states = decoded(dir + "/run.db", "lamina/robot/state", "lamina::RobotState");
  for (const auto& st : states)
    if (st.at("program_running").get<bool>()) {
      cutting = &st;
      break;
    }
  ASSERT_NE(cutting, nullptr) << "no state of the running program in the recording";
  const auto truth = nlohmann::json::parse(read_file(sc.truth));
  const auto xyz = [](const nlohmann::json& v) {
    return Eigen::Vector3d(v.at("x").get<double>(), v.at("y").get<double>(),
                           v.at("z").get<double>());
  };
  Eigen::Matrix4d T_RI_run, T_RI_true;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      T_RI_run(r, c) = used->at("T_robot_image").at("m").at(4 * r + c).get<double>();
      T_RI_true(r, c) = truth.at("T_robot_image_true").at(r).at(c).get<double>();
    }
  const Eigen::Vector4d target = xyz(used->at("target_image_mm")).homogeneous();
  Eigen::Vector3d bit_true, bit_run = xyz(path.at("tcp_flange_mm")), rotvec;
  for (int k = 0; k < 3; ++k) {
    bit_true[k] = truth.at("bit_ball_centre_flange_mm").at(k).get<double>();
    rotvec[k] = cutting->at("tcp_rotvec_rad").at(k).get<double>();
  }
  bit_run.z() -= path.at("burr_radius_mm").get<double>();  // the program's TCP is r_b past it
  const Eigen::Matrix3d R_tool =
      rotvec.norm() > 0 ? Eigen::AngleAxisd(rotvec.norm(), rotvec.normalized()).toRotationMatrix()
                        : Eigen::Matrix3d::Identity();
  const Eigen::Vector3d d_robot =
      (T_RI_run * target - T_RI_true * target).head<3>() + R_tool * (bit_true - bit_run);
  const Eigen::Vector3d d = T_RI_true.topLeftCorner<3, 3>().transpose() * d_robot;
  const Eigen::Vector3d up = xyz(pairs.back().at("up_direction")).normalized();
  const Eigen::Vector3d e1 = up.unitOrthogonal(), e2 = up.cross(e1);
  std::vector<Eigen::Vector3d> lower;
  for (const auto& q : pairs.back().at("pairs"))
    if (q.at("lower_hit").get<bool>()) lower.push_back(xyz(q.at("lower_mm")));
  ASSERT_GE(lower.size(), 3u);
  Eigen::MatrixXd A(lower.size(), 3);
  Eigen::VectorXd h(lower.size());
  for (std::size_t i = 0; i < lower.size(); ++i) {
    A.row(static_cast<Eigen::Index>(i)) << lower[i].dot(e1), lower[i].dot(e2), 1.0;
    h[static_cast<Eigen::Index>(i)] = lower[i].dot(up);
  }
  const Eigen::Vector3d plane = A.colPivHouseholderQr().solve(h);
  const Eigen::Vector3d slope = plane[0] * e1 + plane[1] * e2;
  const double expected_mm = slope.dot(d - d.dot(up) * up) - d.dot(up);
  std::printf(
      "the true ball %+.3f mm along N_d and %.3f mm across it from the believed (lower "
      "surface slope %.2f): expected margin difference (alone - ground) %+.3f mm\n",
      d.dot(up), (d - d.dot(up) * up).norm(), slope.norm(), expected_mm);
  // 0.1 mm: the model is first order (a plane for the lower surface, the displacement at the
  // box centre, the same cut positions in both means); over two registrations of the bench its
  // residual was -0.034 and +0.060 mm while the differences themselves were +0.025 and +0.290.
  // A sign error or a missing term (the bit, the chain) is off by twice the difference.
  EXPECT_NEAR(alone.at("margin_mm").at("mean").get<double>() -
                  with_scan.at("margin_mm").at("mean").get<double>(),
              expected_mm, 0.1);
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
