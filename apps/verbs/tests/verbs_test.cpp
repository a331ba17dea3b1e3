// The verbs as functions, without a command line: what `lamina` prints is what run_<verb> writes
// to its `out`, progress and refusals go to its `err`, and bad input is a core::Error that says
// what was wrong (main turns it into exit 2).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "lamina/core/errors.hpp"
#include "lamina/verbs/components.hpp"
#include "lamina/verbs/info.hpp"
#include "lamina/verbs/phantom.hpp"
#include "lamina/verbs/plan.hpp"
#include "lamina/verbs/sample.hpp"
#include "lamina/verbs/sim_ur5.hpp"
#include "process.hpp"

namespace verbs = lamina::verbs;
using lamina::core::ExitCode;

namespace {

// The error a verb throws, or a failed test when it throws none.
lamina::core::Error error_of(const std::function<void()>& verb) {
  try {
    verb();
  } catch (const lamina::core::Error& e) {
    return e;
  }
  ADD_FAILURE() << "no core::Error thrown";
  return lamina::core::Error("none");
}

std::string write_registration(const std::string& dir) {
  const double now =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  nlohmann::json j = {
      {"registration_id", "verbs-test"},
      {"stamp_unix_s", now},
      {"T_robot_image", {{-1, 0, 0, 420}, {0, -1, 0, -30}, {0, 0, 1, 140}, {0, 0, 0, 1}}}};
  const std::string path = dir + "/reg.json";
  std::ofstream(path) << j.dump();
  return path;
}

// The phantom written once for the tests that plan on it.
const std::string& phantom_dir() {
  static const std::string dir = [] {
    const std::string d = lamina::testing::temp_dir("verbs-phantom");
    verbs::PhantomOptions p;
    p.out = d + "/ph";
    std::ostringstream out, err;
    EXPECT_EQ(verbs::run_phantom(p, out, err), 0) << err.str();
    return p.out;
  }();
  return dir;
}

}  // namespace

TEST(Verbs, ComponentsPrintsEveryTypesPortsAndParametersAsJson) {
  verbs::ComponentsOptions o;
  o.ports = true;
  o.json = true;
  std::ostringstream out, err;
  ASSERT_EQ(verbs::run_components(o, out, err), 0);
  const auto doc = nlohmann::json::parse(out.str());
  bool planner = false;
  for (const auto& c : doc.at("components")) {
    if (c.at("type") != "planner") continue;
    planner = true;
    EXPECT_FALSE(c.at("ports").empty());
    const auto params = c.at("parameters").get<std::vector<std::string>>();
    EXPECT_NE(std::find(params.begin(), params.end(), "layer_mm"), params.end());
  }
  EXPECT_TRUE(planner) << out.str();
  o.ports = false;
  const auto e = error_of([&] { verbs::run_components(o, out, err); });
  EXPECT_EQ(e.exit_code(), ExitCode::kBadInput);
  EXPECT_NE(std::string(e.what()).find("--json needs --ports"), std::string::npos) << e.what();
}

TEST(Verbs, PhantomThenInfoDescribeTheSameVolume) {
  verbs::InfoOptions o;
  o.path = phantom_dir() + "/phantom.nrrd";
  std::ostringstream out, err;
  ASSERT_EQ(verbs::run_info(o, out, err), 0) << err.str();
  const auto info = nlohmann::json::parse(out.str());
  EXPECT_TRUE(info.contains("spacing_mm")) << out.str();

  verbs::PhantomOptions bad;
  bad.out = lamina::testing::temp_dir("verbs-bad-phantom");
  bad.spacing = "0.3,abc";
  EXPECT_EQ(error_of([&] { verbs::run_phantom(bad, out, err); }).exit_code(), ExitCode::kBadInput);
}

TEST(Verbs, PlanFromSettingsAsThePlannerComponentReadsThem) {
  const std::string dir = lamina::testing::temp_dir("verbs-plan");
  verbs::PlanOptions o;
  o.volume = phantom_dir() + "/phantom.nrrd";
  o.box = phantom_dir() + "/box.json";
  o.registration = write_registration(dir);
  o.quiet = true;
  auto plan_hash = [&](std::vector<std::string> settings, const std::string& tag) {
    verbs::PlanOptions p = o;
    p.planner_settings = std::move(settings);
    p.out = dir + "/" + tag;
    std::ostringstream out, err;
    EXPECT_EQ(verbs::run_plan(p, out, err), 0) << err.str();
    const auto summary = nlohmann::json::parse(out.str());
    EXPECT_TRUE(summary.at("verified").get<bool>());
    return summary.at("plan_hash").get<std::string>();
  };
  const auto by_default = plan_hash({}, "default");
  const auto by_name = plan_hash({"layer_mm=0.4"}, "name");
  EXPECT_NE(by_name, by_default);
  EXPECT_EQ(plan_hash({"planner.layer_mm=0.4"}, "prefixed"), by_name);
  // A later setting wins, as a --set after a flag does.
  EXPECT_EQ(plan_hash({"layer_mm=0.3", "layer_mm=0.4"}, "later"), by_name);

  verbs::PlanOptions unknown = o;
  unknown.out = dir + "/unknown";
  unknown.planner_settings = {"layer_nm=0.4"};
  std::ostringstream out, err;
  const auto e = error_of([&] { verbs::run_plan(unknown, out, err); });
  EXPECT_EQ(e.exit_code(), ExitCode::kBadInput);
  EXPECT_NE(std::string(e.what()).find("unknown planner parameter 'layer_nm'"), std::string::npos)
      << e.what();

  // Without a registration the plan is made, written and refused: no program.
  verbs::PlanOptions unregistered = o;
  unregistered.registration.clear();
  unregistered.out = dir + "/refused";
  std::ostringstream refused_out, refused_err;
  EXPECT_EQ(verbs::run_plan(unregistered, refused_out, refused_err), verbs::kPlanRefused);
  EXPECT_NE(refused_err.str().find("plan refused"), std::string::npos) << refused_err.str();
  EXPECT_TRUE(std::filesystem::exists(dir + "/refused/plan.json"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/refused/program.script"));
}

TEST(Verbs, BadFilesAndOptionsAreCoreErrorsThatNameThem) {
  std::ostringstream out, err;
  verbs::SampleOptions sample;
  sample.volume = phantom_dir() + "/phantom.nrrd";
  sample.box = "/nonexistent/box.json";
  sample.out = lamina::testing::temp_dir("verbs-sample") + "/pairs.json";
  const auto missing_box = error_of([&] { verbs::run_sample(sample, out, err); });
  EXPECT_EQ(missing_box.exit_code(), ExitCode::kBadInput);
  EXPECT_NE(std::string(missing_box.what()).find("/nonexistent/box.json"), std::string::npos)
      << missing_box.what();

  // The simulator refuses any address but loopback before it binds anything.
  verbs::SimUr5Options sim;
  sim.host = "10.0.0.1";
  const auto not_loopback = error_of([&] { verbs::run_sim_ur5(sim, out, err); });
  EXPECT_EQ(not_loopback.exit_code(), ExitCode::kBadInput);
  EXPECT_NE(std::string(not_loopback.what()).find("loopback"), std::string::npos);
}
