#include "lamina/registration/base_marker.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "lamina/core/errors.hpp"

namespace lamina::registration {
namespace {

Eigen::Isometry3d rigid(double angle, const Eigen::Vector3d& axis, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("lamina-base-marker-" + std::to_string(::getpid()) + "-" + name))
      .string();
}

TEST(BaseMarker, AStoredRecordGivesBackTrackerToRobotFromTheMarkerAlone) {
  const Eigen::Isometry3d T_RN = rigid(2.1, {0.2, 0.9, -0.3}, {-400, 1300, 500});
  const Eigen::Isometry3d T_R_marker = rigid(0.3, {0, 0, 1}, {-150, 220, 40});  // on the base
  BaseMarkerRecord r;
  r.tool_id = "M_RB";
  r.T_robot_marker = T_R_marker;
  r.registered_unix_ns = 1766500000000000000;
  r.tre_tracker_robot_mm = 0.21;
  r.source = "CT-1/r2";
  r.bit_ball_centre_flange_mm = Eigen::Vector3d(0.13, 0.0, 180.41);
  r.bit_sd_mm = 0.15;
  const std::string path = temp_path("ok.json");
  save_base_marker(path, r);
  const auto back = load_base_marker(path);
  EXPECT_EQ(back.tool_id, "M_RB");
  ASSERT_TRUE(back.bit_ball_centre_flange_mm.has_value());
  EXPECT_TRUE(back.bit_ball_centre_flange_mm->isApprox(*r.bit_ball_centre_flange_mm, 1e-12));
  EXPECT_DOUBLE_EQ(back.bit_sd_mm, 0.15);
  EXPECT_EQ(back.registered_unix_ns, r.registered_unix_ns);
  EXPECT_TRUE(back.T_robot_marker.isApprox(T_R_marker, 1e-12));
  // A later day: the tracker sees the marker relative to M_B; T_RN follows.
  const Eigen::Isometry3d T_N_marker = T_RN.inverse() * T_R_marker;
  const auto T = tracker_robot_from_base_marker(back, T_N_marker);
  EXPECT_LT(disagreement_at_mm(T, T_RN, {100, 50, 900}), 1e-9);
  // M_B bumped 2 mm: the two disagree by 2 mm everywhere (a pure shift).
  Eigen::Isometry3d bumped = T_N_marker;
  bumped.translation() += Eigen::Vector3d(2, 0, 0);
  EXPECT_NEAR(disagreement_at_mm(tracker_robot_from_base_marker(back, bumped), T_RN, {0, 0, 0}),
              2.0, 1e-9);
  std::filesystem::remove(path);
}

TEST(BaseMarker, ABadRecordIsAnErrorNamingTheField) {
  const std::string path = temp_path("bad.json");
  std::ofstream(path)
      << R"({"tool_id": "M_RB", "T_robot_marker": [[1,0,0,0],[0,2,0,0],[0,0,1,0],[0,0,0,1]],
                          "registered_unix_ns": 5, "tre_tracker_robot_mm": 0.2})";
  try {
    load_base_marker(path);
    FAIL() << "a scaled matrix was accepted";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("T_robot_marker"), std::string::npos) << e.what();
  }
  std::ofstream(path) << R"({"tool_id": "M_RB"})";
  EXPECT_THROW(load_base_marker(path), core::Error);
  std::ofstream(path)
      << R"({"tool_id": "M_RB", "T_robot_marker": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]],
             "registered_unix_ns": 5, "tre_tracker_robot_mm": 0.2,
             "bit_ball_centre_flange_mm": [0, 0]})";
  try {
    load_base_marker(path);
    FAIL() << "a bit of two numbers was accepted";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("bit_ball_centre_flange_mm"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(load_base_marker(temp_path("missing.json")), core::Error);
  std::filesystem::remove(path);
}

TEST(BaseMarker, MeanPoseOfNearlyEqualPoses) {
  std::vector<Eigen::Isometry3d> poses;
  for (int k = -2; k <= 2; ++k) poses.push_back(rigid(1.0 + 0.001 * k, {0, 1, 0}, {k * 0.1, 5, 0}));
  const auto m = mean_pose(poses);
  EXPECT_TRUE(m.isApprox(rigid(1.0, {0, 1, 0}, {0, 5, 0}), 1e-6));
  EXPECT_THROW(mean_pose({}), core::InvalidArgument);
}

}  // namespace
}  // namespace lamina::registration
