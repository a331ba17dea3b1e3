// Verification refuses a plan with the first violation named; a verified plan carries a hash
// that changes with its content and a URScript program.
#include <chrono>

#include <gtest/gtest.h>

#include "lamina/core/errors.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/planner/plan.hpp"
#include "lamina/planner/plan_parameters.hpp"
#include "lamina/urscript/urscript.hpp"
#include "test_grids.hpp"

using namespace lamina;
using namespace lamina::planner;

namespace {

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

imaging::Volume soft_volume() {
  return imaging::Volume({60, 60, 40}, Eigen::Vector3d::Constant(0.3), Eigen::Vector3d(-3, -3, -2),
                         Eigen::Matrix3d::Identity(), 40);
}

RegistrationInput registration() {
  RegistrationInput r;
  r.registration_id = "reg-1";
  r.valid = true;
  r.stamp_ns = now_ns();
  Eigen::Matrix3d R = imaging::rotation_about_axis(Eigen::Vector3d(0, 0, 1), 90.0);
  r.T_robot_image.topLeftCorner<3, 3>() = R;
  r.T_robot_image.topRightCorner<3, 1>() = Eigen::Vector3d(400, -100, 50);
  return r;
}

Plan plan_of(const SurfaceGrid& g, const std::optional<RegistrationInput>& reg,
             PlanOptions o = {}) {
  static const imaging::Volume volume = soft_volume();
  o.layers.burr_radius_mm = 1.5;
  return make_plan(g, volume, reg, o, now_ns());
}

const SurfaceGrid& grid() {
  static const SurfaceGrid g = test::make_grid(
      4, 6, 2.0, [](double x, double y) { return 5.0 + 0.1 * x + 0.05 * y; },
      [](double x, double) { return 1.0 + 0.05 * x; });
  return g;
}

}  // namespace

TEST(Verify, AGoodPlanIsVerifiedAndHashed) {
  const Plan p = plan_of(grid(), registration());
  ASSERT_TRUE(p.violations.empty()) << p.violations.front().message;
  EXPECT_TRUE(p.verified());
  EXPECT_EQ(p.plan_hash.rfind("xxh3_128:", 0), 0u);
  EXPECT_EQ(p.plan_hash.size(), 9u + 32u);
  // The program runs the same waypoints, in robot coordinates, with the plan's name on it.
  const auto prog = urscript::parse_program(p.urscript);
  EXPECT_EQ(prog.name, "lamina_" + p.plan_hash.substr(9, 16));
  const auto moves = urscript::movel_targets(prog);
  ASSERT_EQ(moves.size(), p.waypoints().size());
  for (std::size_t i = 0; i < moves.size(); ++i) {
    EXPECT_LT((moves[i].target.position_m * 1000.0 - p.waypoints()[i].tip_robot_mm).norm(), 1e-3);
    EXPECT_NEAR(moves[i].v_m_s * 1000.0, p.waypoints()[i].speed_mm_s, 1e-3);
  }
}

TEST(Verify, TheHashIsDeterministicAndCoversTheContent) {
  const auto reg = registration();
  const Plan a = plan_of(grid(), reg), b = plan_of(grid(), reg);
  EXPECT_EQ(a.plan_hash, b.plan_hash);
  EXPECT_EQ(a.urscript, b.urscript);
  PlanOptions o;
  o.velocity.c_m = 0.3;
  EXPECT_NE(plan_of(grid(), reg, o).plan_hash, a.plan_hash);
  Plan c = a;
  c.path.waypoints[5].speed_mm_s += 0.5;
  EXPECT_NE(plan_hash(c), a.plan_hash);
}

TEST(Verify, NoRegistrationIsRefused) {
  const Plan p = plan_of(grid(), std::nullopt);
  ASSERT_FALSE(p.violations.empty());
  EXPECT_EQ(p.violations.front().check, "registration");
  EXPECT_FALSE(p.verified());
  EXPECT_TRUE(p.urscript.empty());
  EXPECT_TRUE(p.plan_hash.empty());
}

TEST(Verify, StaleInvalidOrNonRigidRegistrationsAreRefused) {
  auto stale = registration();
  stale.stamp_ns -= static_cast<std::int64_t>(3600e9);
  Plan p = plan_of(grid(), stale);
  ASSERT_FALSE(p.verified());
  EXPECT_NE(p.violations.front().message.find("old"), std::string::npos)
      << p.violations.front().message;

  auto invalid = registration();
  invalid.valid = false;
  EXPECT_EQ(plan_of(grid(), invalid).violations.front().check, "registration");

  auto scaled = registration();
  scaled.T_robot_image.topLeftCorner<3, 3>() *= 1.01;
  p = plan_of(grid(), scaled);
  ASSERT_FALSE(p.verified());
  EXPECT_NE(p.violations.front().message.find("rigid"), std::string::npos);
}

// The registration's predicted error at the target must fit in the margin (issue 22, step 5):
// the limit is a fraction of M, refused with both numbers named; unknown TRE is not checked.
TEST(Verify, ARegistrationWhoseTreExceedsTheMarginsAllowanceIsRefused) {
  PlanOptions o;
  o.layers.margin_mm = 1.0;
  auto reg = registration();
  reg.predicted_tre_mm = 0.4;
  EXPECT_TRUE(plan_of(grid(), reg, o).verified());
  reg.predicted_tre_mm = 1.2;
  Plan p = plan_of(grid(), reg, o);
  ASSERT_FALSE(p.verified());
  EXPECT_EQ(p.violations.front().check, "registration");
  EXPECT_NE(p.violations.front().message.find("TRE of 1.200 mm"), std::string::npos)
      << p.violations.front().message;
  EXPECT_NE(p.violations.front().message.find("allowance of 1.000 mm"), std::string::npos)
      << p.violations.front().message;
  o.max_tre_fraction_of_margin = 1.5;
  EXPECT_TRUE(plan_of(grid(), reg, o).verified());
  o.max_tre_fraction_of_margin = 0.3;
  reg.predicted_tre_mm = 0.4;
  EXPECT_FALSE(plan_of(grid(), reg, o).verified());
  reg.predicted_tre_mm = -1;  // not stated
  EXPECT_TRUE(plan_of(grid(), reg, o).verified());
}

TEST(Verify, AWaypointPushedBelowTheFloorIsNamed) {
  Plan p = plan_of(grid(), registration());
  ASSERT_TRUE(p.verified());
  auto& w = p.path.waypoints[40];
  w.tip_image_mm -= (w.floor_clearance_mm + 0.05) * p.up_image;
  w.tip_robot_mm = p.registration->T_robot_image.topLeftCorner<3, 3>() * w.tip_image_mm +
                   p.registration->T_robot_image.topRightCorner<3, 1>();
  const auto v = verify_plan(p, now_ns());
  ASSERT_FALSE(v.empty());
  EXPECT_EQ(v.front().check, "floor");
  EXPECT_EQ(v.front().waypoint, 40);
  EXPECT_NE(v.front().message.find("waypoint 40"), std::string::npos) << v.front().message;
}

TEST(Verify, SpeedsBlendsJumpsAndForgedRobotCoordinatesAreRefused) {
  const Plan good = plan_of(grid(), registration());
  ASSERT_TRUE(good.verified());
  {
    Plan p = good;
    p.path.waypoints[7].speed_mm_s = 30.0;
    const auto v = verify_plan(p, now_ns());
    ASSERT_FALSE(v.empty());
    EXPECT_EQ(v.front().check, "speed");
    EXPECT_EQ(v.front().waypoint, 7);
  }
  {
    Plan p = good;
    p.path.waypoints.back().blend_radius_mm = 0.2;
    EXPECT_EQ(verify_plan(p, now_ns()).front().check, "blend");
    p = good;
    const double seg =
        (p.path.waypoints[11].tip_image_mm - p.path.waypoints[10].tip_image_mm).norm();
    p.path.waypoints[10].blend_radius_mm = 0.6 * seg;
    p.path.waypoints[11].blend_radius_mm = 0.6 * seg;
    EXPECT_EQ(verify_plan(p, now_ns()).front().check, "blend");
  }
  {
    Plan p = good;  // a waypoint dropped: the path jumps two grid cells
    p.path.waypoints.erase(p.path.waypoints.begin() + 2, p.path.waypoints.begin() + 4);
    const auto v = verify_plan(p, now_ns());
    ASSERT_FALSE(v.empty());
    EXPECT_EQ(v.front().check, "continuity");
  }
  {
    Plan p = good;  // robot coordinates that are not the registration applied to the image ones
    p.path.waypoints[3].tip_robot_mm.x() += 0.5;
    EXPECT_EQ(verify_plan(p, now_ns()).front().check, "registration");
  }
  {
    Plan p = good;
    p.path.waypoints[3].speed_mm_s = std::nan("");
    EXPECT_EQ(verify_plan(p, now_ns()).front().check, "values");
  }
  {
    Plan p = good;
    p.path.layer_count += 1;
    EXPECT_EQ(verify_plan(p, now_ns()).front().check, "layers");
  }
}

TEST(Verify, DensificationKeepsTheScallopUnderTheTolerance) {
  PlanOptions o;
  o.scallop_tolerance_mm = 0.05;
  const Plan p = plan_of(grid(), registration(), o);
  ASSERT_TRUE(p.verified()) << p.violations.front().message;
  EXPECT_NEAR(p.grid_stepover_mm, 2.0, 1e-9);
  EXPECT_GT(p.grid_scallop_mm, 0.3);  // 1.5 - sqrt(2.25 - 1) = 0.382 mm ridges on the light grid
  EXPECT_LE(p.plan_scallop_mm, 0.05 + 1e-12);
  EXPECT_GT(p.densify_factor, 1u);
  o.scallop_tolerance_mm = 0;
  const Plan q = plan_of(grid(), registration(), o);
  EXPECT_EQ(q.densify_factor, 1u);
  EXPECT_LT(q.waypoints().size(), p.waypoints().size());
}

TEST(Verify, BadOptionsAreRefusedBeforePlanning) {
  PlanOptions o;
  o.layers.layer_thickness_mm = 2.0;  // > r_b 1.5
  EXPECT_THROW(plan_of(grid(), registration(), o), lamina::core::InvalidArgument);
  o = PlanOptions{};
  o.velocity.c_m = 0;
  EXPECT_THROW(plan_of(grid(), registration(), o), lamina::core::InvalidArgument);
}

// The planner component and `lamina plan` read their settings through read_planner_settings:
// its defaults are PlanOptions', it reads exactly the names it lists, and a bad value names
// the parameter.
TEST(PlannerSettings, DefaultsAreThePlanOptionsAndEveryListedNameIsRead) {
  lamina::core::Parameters empty(YAML::Node(YAML::NodeType::Map), "test");
  empty.declare(lamina::planner::planner_setting_names());
  const auto s = lamina::planner::read_planner_settings(empty);
  const lamina::planner::PlanOptions defaults;
  EXPECT_EQ(s.plan.layers.margin_mm, defaults.layers.margin_mm);
  EXPECT_EQ(s.plan.layers.layer_thickness_mm, defaults.layers.layer_thickness_mm);
  EXPECT_EQ(s.plan.velocity.c_m, defaults.velocity.c_m);
  EXPECT_EQ(s.plan.velocity.v_min_mm_s, defaults.velocity.v_min_mm_s);
  EXPECT_EQ(s.plan.velocity.v_max_mm_s, defaults.velocity.v_max_mm_s);
  EXPECT_EQ(s.plan.scallop_tolerance_mm, defaults.scallop_tolerance_mm);
  EXPECT_EQ(s.plan.acceleration_m_s2, defaults.acceleration_m_s2);
  EXPECT_FALSE(s.tcp_offset_mm.has_value());
  EXPECT_EQ(empty.read_names(), lamina::planner::planner_setting_names());

  lamina::core::Parameters set(
      lamina::core::make_params({{"layer_mm", 0.4}, {"tcp_offset_mm", "0,0,180"}}), "test");
  const auto t = lamina::planner::read_planner_settings(set);
  EXPECT_EQ(t.plan.layers.layer_thickness_mm, 0.4);
  ASSERT_TRUE(t.tcp_offset_mm.has_value());
  EXPECT_EQ(t.plan.tcp_offset_mm, Eigen::Vector3d(0, 0, 180));

  lamina::core::Parameters bad(lamina::core::make_params({{"tcp_offset_mm", "0,0"}}), "test");
  try {
    lamina::planner::read_planner_settings(bad);
    FAIL() << "a two-component offset must be refused";
  } catch (const lamina::core::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("'tcp_offset_mm'"), std::string::npos) << e.what();
  }
}
