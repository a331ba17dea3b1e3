// The world the simulators share (sim_world.hpp): the markers on the patient and on the robot's
// base, and the probe's divot, put into the NDI simulator's scene; a tool placed twice, a world
// marker the tracker does not track and a tool placed nowhere are errors that name the tool.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "lamina/core/errors.hpp"
#include "ndi_sim.hpp"
#include "process.hpp"
#include "sim_world.hpp"

namespace verbs = lamina::verbs;
namespace ndi = lamina::sim::ndi;

namespace {

nlohmann::json rows(const Eigen::Isometry3d& T) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) j.push_back({T(r, 0), T(r, 1), T(r, 2), T(r, 3)});
  return j;
}

// A world with the patient turned and moved in the camera frame, M_B and M_R on it, M_RB on
// the robot's base and a divot; `edit` changes it before it is written.
std::string write_world(const std::string& dir,
                        const std::function<void(nlohmann::json&)>& edit = {}) {
  Eigen::Isometry3d T_camera_image = Eigen::Isometry3d::Identity();
  T_camera_image.rotate(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  T_camera_image.pretranslate(Eigen::Vector3d(10, -20, -1400));
  Eigen::Isometry3d T_image_MB = Eigen::Isometry3d::Identity();
  T_image_MB.translate(Eigen::Vector3d(5, 6, 7));
  T_image_MB.rotate(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()));
  Eigen::Isometry3d T_robot_MRB = Eigen::Isometry3d::Identity();
  T_robot_MRB.translate(Eigen::Vector3d(150, -200, 60));
  nlohmann::json w = {{"T_camera_robot", rows(Eigen::Isometry3d::Identity())},
                      {"T_camera_image", rows(T_camera_image)},
                      {"bit", {{"ball_centre_flange_mm", {0, 0, 180}}, {"radius_mm", 1.5}}},
                      {"markers",
                       {{{"tool_id", "M_B"}, {"T_image_marker", rows(T_image_MB)}},
                        {{"tool_id", "M_RB"}, {"T_robot_marker", rows(T_robot_MRB)}}}},
                      {"probe_divot_camera_mm", {-40, 60, -1420}}};
  if (edit) edit(w);
  const std::string path = dir + "/world.json";
  std::ofstream(path) << w.dump();
  return path;
}

const char* kScene = R"({"tools": [
  {"tool_id": "M_B"},
  {"tool_id": "M_P", "motion": "touch_burr", "tip_in_tool_mm": [0, 0, -160]},
  {"tool_id": "M_RB", "motion": "robot_mounted"}]})";

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const lamina::core::Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no core::Error";
  return "";
}

}  // namespace

TEST(SimWorld, TheWorldPlacesThePatientsMarkersTheRobotsMarkerAndTheDivot) {
  const std::string dir = lamina::testing::temp_dir("sim-world");
  const verbs::SimWorld world = verbs::load_sim_world(write_world(dir));
  ndi::Scene scene = ndi::parse_scene(kScene);
  EXPECT_FALSE(scene.tools[0].placed);
  verbs::place_in_world(world, scene);
  EXPECT_NO_THROW(verbs::require_placed(scene));
  // M_B on the patient: T_camera_image T_image_marker, in the camera frame.
  const Eigen::Isometry3d expected = world.T_camera_image * world.markers[0].T_body_marker;
  EXPECT_LT((scene.tools[0].position_mm - expected.translation()).norm(), 1e-9);
  EXPECT_LT(scene.tools[0].orientation.angularDistance(Eigen::Quaterniond(expected.linear())),
            1e-9);
  // The probe pivots in the world's divot; M_RB keeps its pose in R (the device adds the base).
  EXPECT_EQ(scene.tools[1].pivot_mm, Eigen::Vector3d(-40, 60, -1420));
  EXPECT_EQ(scene.tools[2].position_mm, Eigen::Vector3d(150, -200, 60));
}

TEST(SimWorld, AToolPlacedTwiceUntrackedOrNowhereIsAnErrorNamingIt) {
  const std::string dir = lamina::testing::temp_dir("sim-world-bad");
  const auto placed_by_both = message_of([&] {
    ndi::Scene scene = ndi::parse_scene(
        R"({"tools": [{"tool_id": "M_B", "position_mm": [0, 0, -1500]},
                      {"tool_id": "M_P", "motion": "pivot"}, {"tool_id": "M_RB", "motion": "robot_mounted"}]})");
    verbs::place_in_world(verbs::load_sim_world(write_world(dir)), scene);
  });
  EXPECT_NE(placed_by_both.find("M_B: placed by both"), std::string::npos) << placed_by_both;

  const auto untracked = message_of([&] {
    ndi::Scene scene = ndi::parse_scene(R"({"tools": [{"tool_id": "M_B"}]})");
    verbs::place_in_world(verbs::load_sim_world(write_world(dir)), scene);
  });
  EXPECT_NE(untracked.find("tracks no tool M_RB"), std::string::npos) << untracked;

  const auto wrong_motion = message_of([&] {
    ndi::Scene scene = ndi::parse_scene(R"({"tools": [{"tool_id": "M_B"}, {"tool_id": "M_RB"}]})");
    verbs::place_in_world(verbs::load_sim_world(write_world(dir)), scene);
  });
  EXPECT_NE(wrong_motion.find("M_RB: the world fixes it on the robot's base"), std::string::npos)
      << wrong_motion;

  const auto nowhere = message_of([&] {
    ndi::Scene scene = ndi::parse_scene(R"({"tools": [{"tool_id": "M_R"}]})");
    verbs::require_placed(scene);
  });
  EXPECT_NE(nowhere.find("tool M_R has no pose"), std::string::npos) << nowhere;

  const auto both_bodies = message_of([&] {
    verbs::load_sim_world(write_world(dir, [](nlohmann::json& w) {
      w["markers"][0]["T_robot_marker"] = w["markers"][0]["T_image_marker"];
    }));
  });
  EXPECT_NE(both_bodies.find("markers[0] (M_B) must have one of"), std::string::npos)
      << both_bodies;

  const auto not_rigid = message_of([&] {
    verbs::load_sim_world(
        write_world(dir, [](nlohmann::json& w) { w["markers"][1]["T_robot_marker"][0][0] = 2.0; }));
  });
  EXPECT_NE(not_rigid.find("markers[1].T_robot_marker is not a rigid transform"), std::string::npos)
      << not_rigid;
}
