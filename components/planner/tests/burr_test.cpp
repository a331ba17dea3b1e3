// The planner's one quantity from a tool calibration is the burr ball's centre in the flange
// frame: a calibration at the bit's edge and one at the ball's centre give the same path, from
// the library, from the component's parameters and from a calibration file.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "lamina/core/clock.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/core/parameters.hpp"
#include "lamina/imaging/volume.hpp"
#include "lamina/planner/burr.hpp"
#include "lamina/planner/plan.hpp"
#include "lamina/planner/plan_files.hpp"
#include "lamina/planner/plan_parameters.hpp"
#include "test_grids.hpp"

using namespace lamina;
using namespace lamina::planner;

namespace {

PlannerSettings settings_of(std::initializer_list<std::pair<std::string, core::ParamValue>> p) {
  return read_planner_settings(core::Parameters(core::make_params(p), "test"));
}

Plan plan_with(const PlanOptions& o) {
  static const imaging::Volume volume({60, 60, 40}, Eigen::Vector3d::Constant(0.3),
                                      Eigen::Vector3d(-3, -3, -2), Eigen::Matrix3d::Identity(), 40);
  static const SurfaceGrid grid = test::make_grid(
      4, 6, 2.0, [](double x, double y) { return 5.0 + 0.1 * x + 0.05 * y; },
      [](double x, double) { return 1.0 + 0.05 * x; });
  RegistrationInput r;
  r.registration_id = "reg-burr";
  r.valid = true;
  r.stamp_ns = core::realtime_ns();
  r.T_robot_image.topRightCorner<3, 1>() = Eigen::Vector3d(400, -100, 50);
  return make_plan(grid, volume, r, o, core::realtime_ns());
}

}  // namespace

TEST(Burr, TheEdgeIsTheCentrePlusTheRadiusAlongTheBitAxis) {
  const Eigen::Vector3d edge(0, 0, 181.5);
  EXPECT_LT(
      (ball_centre_in_flange_mm(edge, CalibratedPoint::kBallEdge, 1.5) - Eigen::Vector3d(0, 0, 180))
          .norm(),
      1e-12);
  EXPECT_EQ(ball_centre_in_flange_mm(edge, CalibratedPoint::kBallCentre, 1.5), edge);
  // A tilted holder: the axis need not be unit length, only its direction counts.
  const Eigen::Vector3d c = ball_centre_in_flange_mm(
      Eigen::Vector3d(10, 0, 100), CalibratedPoint::kBallEdge, 2.0, Eigen::Vector3d(3, 0, 0));
  EXPECT_LT((c - Eigen::Vector3d(8, 0, 100)).norm(), 1e-12);
  EXPECT_THROW(ball_centre_in_flange_mm(edge, CalibratedPoint::kBallEdge, 0.0),
               core::InvalidArgument);
  EXPECT_THROW(
      ball_centre_in_flange_mm(edge, CalibratedPoint::kBallEdge, 1.5, Eigen::Vector3d::Zero()),
      core::InvalidArgument);
  EXPECT_THROW(ball_centre_in_flange_mm(Eigen::Vector3d(0, 0, std::nan("")),
                                        CalibratedPoint::kBallCentre, 1.5),
               core::InvalidArgument);
}

TEST(Burr, PointNamesAreTheBurrsOnly) {
  EXPECT_EQ(parse_calibrated_point("ball_centre"), CalibratedPoint::kBallCentre);
  EXPECT_EQ(parse_calibrated_point(""), CalibratedPoint::kBallCentre);
  EXPECT_EQ(parse_calibrated_point("ball_edge"), CalibratedPoint::kBallEdge);
  try {
    parse_calibrated_point("probe_tip");
    FAIL() << "a probe's tip taken as the burr";
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("ball_centre or ball_edge"), std::string::npos);
  }
  EXPECT_STREQ(calibrated_point_name(CalibratedPoint::kBallEdge), "ball_edge");
}

TEST(Burr, ACalibrationAtTheEdgeAndOneAtTheCentreGiveTheSamePath) {
  // The component's and `lamina plan`'s parameters.
  const auto centre = settings_of({{"tcp_offset_mm", "0,0,180"}});
  const auto edge =
      settings_of({{"tcp_offset_mm", "0,0,181.5"}, {"tcp_offset_point", "ball_edge"}});
  ASSERT_TRUE(centre.tcp_offset_mm && edge.tcp_offset_mm);
  EXPECT_LT((*edge.tcp_offset_mm - *centre.tcp_offset_mm).norm(), 1e-12);
  const Plan a = plan_with(centre.plan), b = plan_with(edge.plan);
  ASSERT_TRUE(a.verified()) << a.violations.front().message;
  EXPECT_EQ(a.plan_hash, b.plan_hash);
  EXPECT_EQ(a.urscript, b.urscript);
  // The edge value taken as a centre would move the path: the test can tell the two apart.
  const auto wrong = settings_of({{"tcp_offset_mm", "0,0,181.5"}});
  EXPECT_NE(plan_with(wrong.plan).plan_hash, a.plan_hash);

  // A calibration file says which point it holds.
  const auto dir =
      std::filesystem::temp_directory_path() /
      ("lamina_burr_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  std::filesystem::create_directories(dir);
  const auto file = (dir / "cal.json").string();
  std::ofstream(file) << R"({"t_tool_tip_mm": [0, 0, 181.5], "point": "ball_edge"})";
  const auto cal = load_tcp_offset_json(file);
  EXPECT_EQ(cal.point, CalibratedPoint::kBallEdge);
  PlanOptions from_file;
  from_file.tcp_offset_mm =
      ball_centre_in_flange_mm(cal.point_flange_mm, cal.point, from_file.layers.burr_radius_mm);
  EXPECT_EQ(plan_with(from_file).plan_hash, a.plan_hash);
  std::ofstream(file) << R"({"t_tool_tip_mm": [0, 0, 181.5], "point": "probe_tip"})";
  try {
    load_tcp_offset_json(file);
    FAIL() << "a probe tip accepted as the bit's calibration";
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find(file + ": point:"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}
