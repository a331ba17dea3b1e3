// `lamina plan` as the user runs it on the phantom written by `lamina phantom`: a verified plan
// with its program, pictures and files; nothing below the analytic floor; refused without a
// registration (exit 3, no program); bad input exits 2 with the field named.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "lamina/imaging/phantom.hpp"
#include "lamina/urscript/urscript.hpp"
#include "process.hpp"

using namespace std::chrono_literals;
using lamina::testing::ChildProcess;

namespace {

std::string write_registration(const std::string& dir, double age_s = 0) {
  const double now =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  nlohmann::json j = {
      {"registration_id", "test-reg"},
      {"stamp_unix_s", now - age_s},
      {"T_robot_image", {{-1, 0, 0, 420}, {0, -1, 0, -30}, {0, 0, 1, 140}, {0, 0, 0, 1}}}};
  const std::string path = dir + "/reg.json";
  std::ofstream(path) << j.dump();
  return path;
}

std::string phantom(const std::string& dir) {
  ChildProcess p({LAMINA_EXE, "phantom", "--out", dir + "/ph"}, dir + "/phantom.log");
  EXPECT_EQ(p.wait(120s), 0) << p.log();
  return dir + "/ph";
}

}  // namespace

TEST(PlanCli, PhantomToAVerifiedPlanWithItsProgramAndPictures) {
  const auto dir = lamina::testing::temp_dir("plan-cli");
  const auto ph = phantom(dir);
  std::ofstream(dir + "/cal.json") << R"({"t_tool_tip_mm": [0.5, -0.2, 182.5]})";
  ChildProcess plan({LAMINA_EXE, "plan", ph + "/phantom.nrrd", "--box", ph + "/box.json",
                     "--registration", write_registration(dir), "--tool-calibration",
                     dir + "/cal.json", "--out", dir + "/out", "--quiet"},
                    dir + "/plan.log");
  ASSERT_EQ(plan.wait(120s), 0) << plan.log();
  const auto summary = nlohmann::json::parse(plan.log());
  ASSERT_TRUE(summary.at("verified").get<bool>());
  const auto hash = summary.at("plan_hash").get<std::string>();
  const auto j = nlohmann::json::parse(lamina::testing::read_file(dir + "/out/plan.json"));
  EXPECT_EQ(j.at("plan_hash").get<std::string>(), hash);
  EXPECT_TRUE(j.at("violations").empty());
  for (const char* png : {"/out/speed_force.png", "/out/layers.png"})
    EXPECT_GT(std::filesystem::file_size(dir + png), 5000u) << png;
  // The program: named after the plan, the calibrated TCP, one movel per waypoint.
  const auto program =
      lamina::urscript::parse_program(lamina::testing::read_file(dir + "/out/program.script"));
  EXPECT_EQ(program.name, "lamina_" + hash.substr(9, 16));
  const auto* tcp = std::get_if<lamina::urscript::SetTcp>(&program.statements.front());
  ASSERT_NE(tcp, nullptr);
  EXPECT_NEAR(tcp->tcp.position_m.z(), 0.1825 + 0.0015, 1e-9);  // the ball's centre + r_b: its tip
  const auto& wps = j.at("waypoints");
  EXPECT_EQ(lamina::urscript::movel_targets(program).size(), wps.size());
  // Nothing below the analytic floor LS + M (the sampled surfaces are within a few hundredths
  // of a millimetre of the true ones, and the default isoline sits inside the cortex).
  const lamina::imaging::PhantomModel model{lamina::imaging::PhantomOptions{}};
  const double margin = j.at("options").at("margin_mm").get<double>();
  double lowest = 1e9;
  for (const auto& w : wps) {
    const auto p = w.at("tip_image_mm");
    const Eigen::Vector3d a =
        model.image_to_anat({p[0].get<double>(), p[1].get<double>(), p[2].get<double>()});
    if (model.lamina_exists_at(a.x(), a.y()))
      lowest = std::min(lowest, a.z() - model.lower_surface_z(a.x(), a.y()) - margin);
    EXPECT_GE(w.at("floor_clearance_mm").get<double>(), -1e-6);
  }
  EXPECT_GE(lowest, -0.05) << "a waypoint is " << -lowest << " mm below the analytic LS + M";
  // The CSV has a header and one row per waypoint.
  std::ifstream csv(dir + "/out/plan.csv");
  std::size_t lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, wps.size() + 1);
}

TEST(PlanCli, WithoutARegistrationThePlanIsRefusedAndNoProgramWritten) {
  const auto dir = lamina::testing::temp_dir("plan-cli-noreg");
  const auto ph = phantom(dir);
  ChildProcess plan({LAMINA_EXE, "plan", ph + "/phantom.nrrd", "--box", ph + "/box.json", "--out",
                     dir + "/out", "--quiet"},
                    dir + "/plan.log");
  ASSERT_EQ(plan.wait(120s), 3) << plan.log();
  EXPECT_NE(plan.log().find("no registration"), std::string::npos) << plan.log();
  EXPECT_FALSE(std::filesystem::exists(dir + "/out/program.script"));
  const auto j = nlohmann::json::parse(lamina::testing::read_file(dir + "/out/plan.json"));
  EXPECT_FALSE(j.at("verified").get<bool>());
  // A stale registration is refused the same way.
  ChildProcess stale(
      {LAMINA_EXE, "plan", ph + "/phantom.nrrd", "--box", ph + "/box.json", "--registration",
       write_registration(dir, 7200), "--out", dir + "/out2", "--quiet"},
      dir + "/stale.log");
  ASSERT_EQ(stale.wait(120s), 3) << stale.log();
  EXPECT_NE(stale.log().find("old"), std::string::npos) << stale.log();
}

TEST(PlanCli, BadInputExitsTwoNamingTheProblem) {
  const auto dir = lamina::testing::temp_dir("plan-cli-bad");
  const auto ph = phantom(dir);
  const auto reg = write_registration(dir);
  struct Case {
    std::vector<std::string> extra;
    std::string expect;
  };
  std::ofstream(dir + "/bad_reg.json")
      << R"({"T_robot_image": [[1,0,0,0],[0,1,0,0],[0,0,1,"x"],[0,0,0,1]]})";
  const Case cases[] = {
      {{"--registration", reg, "--layer", "2", "--burr-radius", "1"},
       "larger than the burr radius"},
      {{"--registration", reg, "--cm", "0"}, "C_m must be > 0"},
      {{"--registration", reg, "--vmin", "30"}, "above v_max"},
      {{"--registration", dir + "/bad_reg.json"}, "T_robot_image[2][3]"},
      {{"--registration", dir + "/missing.json"}, "cannot open"},
  };
  int n = 0;
  for (const auto& c : cases) {
    std::vector<std::string> args = {LAMINA_EXE,       "plan",  ph + "/phantom.nrrd", "--box",
                                     ph + "/box.json", "--out", dir + "/o",           "--quiet"};
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    ChildProcess p(args, dir + "/bad" + std::to_string(++n) + ".log");
    EXPECT_EQ(p.wait(60s), 2) << p.log();
    EXPECT_NE(p.log().find(c.expect), std::string::npos)
        << "expected '" << c.expect << "' in: " << p.log();
  }
}

// Every planner parameter is settable from `lamina plan` as the planner component takes it: a
// flag and `--set planner.NAME=VALUE` give the same plan; an unknown name is an error.
TEST(PlanCli, PlannerParametersAsTheComponentTakesThem) {
  const auto dir = lamina::testing::temp_dir("plan-cli-set");
  const auto ph = phantom(dir);
  const auto reg = write_registration(dir);
  auto plan_hash = [&](const std::vector<std::string>& extra, const std::string& tag) {
    std::vector<std::string> args = {
        LAMINA_EXE, "plan",  ph + "/phantom.nrrd", "--box",  ph + "/box.json", "--registration",
        reg,        "--out", dir + "/" + tag,      "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    ChildProcess p(args, dir + "/" + tag + ".log");
    EXPECT_EQ(p.wait(120s), 0) << p.log();
    return nlohmann::json::parse(p.log()).at("plan_hash").get<std::string>();
  };
  const auto by_default = plan_hash({}, "default");
  const auto by_flag = plan_hash({"--layer", "0.4"}, "flag");
  const auto by_set = plan_hash({"--set", "planner.layer_mm=0.4"}, "set");
  EXPECT_NE(by_flag, by_default);
  EXPECT_EQ(by_set, by_flag);
  // A parameter without a flag (the blend bound) is reachable through --set too.
  EXPECT_NE(plan_hash({"--set", "planner.blend_max_mm=0.2"}, "blend"), by_default);

  const std::vector<std::pair<std::vector<std::string>, std::string>> bad = {
      {{"--set", "planner.layer_nm=0.4"}, "unknown planner parameter 'layer_nm'"},
      {{"--set", "planner.margin_mm=20"}, "'margin_mm' must be a finite number in [0, 10]"},
      {{"--set", "planner.velocity=fast"}, "'velocity' must be one of {image, constant}"},
      {{"--set", "layer_mm"}, "expected planner.NAME=VALUE"},
  };
  int n = 0;
  for (const auto& [extra, expect] : bad) {
    std::vector<std::string> args = {LAMINA_EXE,       "plan",  ph + "/phantom.nrrd", "--box",
                                     ph + "/box.json", "--out", dir + "/bad",         "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    ChildProcess p(args, dir + "/bad" + std::to_string(++n) + ".log");
    EXPECT_EQ(p.wait(60s), 2) << p.log();
    EXPECT_NE(p.log().find(expect), std::string::npos)
        << "expected '" << expect << "' in: " << p.log();
  }
}
