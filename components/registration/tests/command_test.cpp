// `lamina register` as a function: JSON in, JSON out, one-line errors naming the field, exit 2.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include "lamina/imaging/phantom.hpp"
#include "lamina/registration/command.hpp"

namespace lamina::registration {
namespace {

namespace fs = std::filesystem;
const std::string kExamples = LAMINA_REGISTRATION_EXAMPLES;

struct CommandRun {
  int rc;
  nlohmann::json out;
  std::string err;
};

CommandRun run(const std::string& mode, const std::string& input, VolumeLoader loader = {},
               const std::string& config = "") {
  std::ostringstream out, err;
  RegisterCommand cmd{mode, input, config, std::move(loader)};
  const int rc = run_register_command(cmd, out, err);
  CommandRun r{rc, nullptr, err.str()};
  if (rc == 0) r.out = nlohmann::json::parse(out.str());
  return r;
}

std::string write_temp(const std::string& name, const std::string& text) {
  const fs::path dir =
      fs::temp_directory_path() / ("lamina_register_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}

void expect_one_line_error(const CommandRun& r, const std::string& field) {
  EXPECT_EQ(r.rc, 2);
  EXPECT_EQ(r.err.rfind("error: " + field, 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST(RegisterCommand, PivotExample) {
  const CommandRun r = run("pivot", kExamples + "/pivot_poses.json");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(r.out["method"], "least_squares");
  const auto& t = r.out["t_tool_tip_mm"];
  EXPECT_LT(
      std::hypot(t[0].get<double>() - 2.0, t[1].get<double>() + 3.0, t[2].get<double>() - 180.0),
      0.1)
      << t;
  EXPECT_EQ(r.out["comparison"]["method"], "sphere_iteration");
  EXPECT_TRUE(r.out["comparison"]["converged"].get<bool>());
  // The paper's iteration is noisier (pivot_test prints by how much) but in the same place.
  EXPECT_LT(r.out["comparison"]["tip_difference_mm"].get<double>(), 2.0);
  EXPECT_EQ(r.out["pose_count"], 6);
}

TEST(RegisterCommand, PairedAndChainExamples) {
  const CommandRun paired = run("paired", kExamples + "/paired_image_tracker.json");
  ASSERT_EQ(paired.rc, 0) << paired.err;
  EXPECT_LT(paired.out["fre_mm"].get<double>(), 0.3);
  EXPECT_GT(paired.out["predicted_tre_mm"].get<double>(), 0.0);
  EXPECT_TRUE(paired.out.contains("T_N_I"));
  const CommandRun chain = run("chain", kExamples + "/chain.json");
  ASSERT_EQ(chain.rc, 0) << chain.err;
  // T_RN * T_NI applied to (19, -13, 42): T_NI gives (-131, 18, -913), T_RN (332, -251, -873).
  const auto& p = chain.out["target_robot_mm"];
  EXPECT_NEAR(p[0].get<double>(), 332.0, 1e-9);
  EXPECT_NEAR(p[1].get<double>(), -251.0, 1e-9);
  EXPECT_NEAR(p[2].get<double>(), -873.0, 1e-9);
}

TEST(RegisterCommand, FiducialsFromAVolume) {
  const imaging::PhantomModel model;
  const CommandRun r = run("fiducials", "phantom", [](const std::string&) {
    return imaging::generate_phantom(imaging::PhantomOptions{});
  });
  ASSERT_EQ(r.rc, 0) << r.err;
  ASSERT_EQ(r.out["fiducials"].size(), 6u);
  const auto truth = model.ball_centres_image_mm();
  for (std::size_t k = 0; k < 6; ++k) {
    const auto& p = r.out["fiducials"][k]["position_mm"];
    EXPECT_LT((Eigen::Vector3d(p[0], p[1], p[2]) - truth[k]).norm(), 0.1);
  }
  const CommandRun missing =
      run("fiducials", "/nonexistent.nrrd", [](const std::string& path) -> imaging::Volume {
        throw std::runtime_error("no file " + path);
      });
  expect_one_line_error(missing, "volume");
}

TEST(RegisterCommand, BadInputIsOneLineNamingTheField) {
  expect_one_line_error(run("pivot", "/nonexistent/poses.json"), "input");
  expect_one_line_error(run("pivot", write_temp("bad.json", "{\"poses\": [")), "input");
  expect_one_line_error(run("pivot", write_temp("empty.json", "{}")), "poses");
  expect_one_line_error(
      run("paired", write_temp("nan.json", R"({"source_points_mm": [[0,0,0],[1,0,0],[0,1,0]],
      "target_points_mm": [[0,0,0],[1,null,0],[0,1,0]]})")),
      "target_points_mm[1][1]");
  expect_one_line_error(
      run("paired", write_temp("few.json", R"({"source_points_mm": [[0,0,0],[1,0,0]],
      "target_points_mm": [[0,0,0],[1,0,0]]})")),
      "source_points_mm");
  expect_one_line_error(
      run("paired",
          write_temp("collinear.json", R"({"source_points_mm": [[0,0,0],[10,0,0],[20,0,0],[30,0,0]],
      "target_points_mm": [[0,0,0],[10,0,0],[20,0,0],[30,0,0]]})")),
      "source_points_mm");
  expect_one_line_error(run("pivot", write_temp("three.json", R"({"poses": [
      {"position_mm": [0,0,0], "rotation_vector_rad": [0,0,0]},
      {"position_mm": [0,0,0], "rotation_vector_rad": [0.5,0,0]},
      {"position_mm": [0,0,0], "rotation_vector_rad": [0,0.5,0]}]})")),
                        "poses");
  expect_one_line_error(
      run("pivot", write_temp("noorient.json", R"({"poses": [{"position_mm": [0,0,0]}]})")),
      "poses[0]");
  expect_one_line_error(
      run("chain", write_temp("chain.json",
                              R"({"T_robot_tracker": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})")),
      "T_tracker_image");
  expect_one_line_error(
      run("paired", write_temp("corr.json", R"({"source_points_mm": [[0,0,0],[10,0,0],[0,10,0]],
      "target_points_mm": [[0,0,0],[10,0,0],[0,10,0]], "correspondence": "maybe"})")),
      "correspondence");
  expect_one_line_error(run("align", kExamples + "/chain.json"), "mode");
}

}  // namespace
}  // namespace lamina::registration
