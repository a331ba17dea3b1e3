// The rule engine alone (no DDS): one test per rule that fails when the rule is removed (each
// checks the exact rule id and, where there is one, that the value just inside the threshold
// does not fire), the latch and its re-arm, and random garbage that must never crash.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Geometry>

#include "lamina/core/errors.hpp"
#include "lamina/safety_monitor/derived_floor.hpp"
#include "lamina/safety_monitor/program_check.hpp"
#include "lamina/safety_monitor/rules.hpp"
#include "lamina/urscript/urscript.hpp"

namespace sm = lamina::safety_monitor;

namespace {

constexpr std::int64_t kMs = 1000000;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

bool has_rule(const std::vector<sm::Violation>& v, const std::string& rule) {
  for (const auto& x : v) {
    if (x.rule == rule) return true;
  }
  return false;
}

// A straight plan along +x_R at z = 300 mm, floor 1 mm under the tips, v_max 10 mm/s.
sm::Plan straight_plan(const std::string& hash = "plan-1") {
  sm::Plan p;
  p.plan_hash = hash;
  p.registration_id = "reg-1";
  p.verified = true;
  p.up_direction_robot = Eigen::Vector3d::UnitZ();
  p.v_max_mm_s = 10.0;
  p.burr_radius_mm = 1.5;
  for (int i = 0; i <= 10; ++i) {
    sm::PlanPoint w;
    w.tip_robot_mm = Eigen::Vector3d(400.0 + 2.0 * i, 0.0, 300.0);
    w.floor_clearance_mm = 1.0;
    w.speed_mm_s = 5.0;
    p.points.push_back(w);
  }
  return p;
}

// The program a planner would send for plan p (the same generator, the tool pointing down).
std::string script_of(const sm::Plan& p,
                      const Eigen::Vector3d& tcp_flange_mm = Eigen::Vector3d(0, 0, 181.5)) {
  std::vector<lamina::urscript::ScriptWaypoint> w;
  for (const auto& pt : p.points) w.push_back({pt.tip_robot_mm, pt.speed_mm_s, 0.0});
  lamina::urscript::ProgramOptions o;
  o.tcp_offset_mm = tcp_flange_mm;
  o.tool_rotvec_rad = lamina::urscript::tool_rotvec_pointing_down(p.up_direction_robot);
  return lamina::urscript::generate_program(w, o);
}

sm::Program program_of(const std::string& id, const std::string& hash,
                       const sm::Plan& runs = straight_plan()) {
  return {id, hash, script_of(runs)};
}

struct Rig {
  sm::Thresholds th;
  std::unique_ptr<sm::SafetyRules> rules;
  std::int64_t now = 1000 * kMs;
  double ctrl_s = 100.0;

  explicit Rig(sm::Thresholds t = {}) : th(std::move(t)) {
    rules = std::make_unique<sm::SafetyRules>(th);
  }

  sm::RobotSample state(Eigen::Vector3d tip_mm, Eigen::Vector3d v_mm_s = Eigen::Vector3d::Zero(),
                        double force_n = 0.0, bool running = false) {
    sm::RobotSample s;
    s.t_ns = now;
    s.controller_time_s = ctrl_s;
    for (int k = 0; k < 3; ++k) {
      s.tcp_position_m[static_cast<std::size_t>(k)] = tip_mm[k] / 1000.0;
      s.tcp_speed_m_s[static_cast<std::size_t>(k)] = v_mm_s[k] / 1000.0;
    }
    s.tcp_force_n[2] = force_n;
    s.program_running = running;
    return s;
  }
  // Advances 2 ms (one e-Series period) and feeds a state.
  std::vector<sm::Violation> step(Eigen::Vector3d tip_mm,
                                  Eigen::Vector3d v_mm_s = Eigen::Vector3d::Zero(),
                                  double force_n = 0.0, bool running = false) {
    now += 2 * kMs;
    ctrl_s += 0.002;
    return rules->on_robot_state(state(tip_mm, v_mm_s, force_n, running));
  }
  void registration(const std::string& id = "reg-1", bool valid = true) {
    sm::RegistrationSample r;
    r.registration_id = id;
    r.valid = valid;
    r.numbers = {1, 0, 0, 0};
    rules->on_registration(r, now);
  }
  // A plan, a registration, a fresh state at rest on the path, and the re-arm.
  void armed_with_plan() {
    rules->on_plan(straight_plan(), now);
    registration();
    step({400, 0, 300});
    auto r = rules->rearm(now);
    ASSERT_TRUE(r.armed) << r.reason;
  }
};

const Eigen::Vector3d kOnPath(410.0, 0.0, 300.0);
const Eigen::Vector3d kFeed(5.0, 0.0, 0.0);  // 5 mm/s along the path

}  // namespace

// ------------------------------------------------------------------------------ geometry
TEST(PlanGeometry, FloorIsTheTipMinusClearanceAlongUpInterpolatedOnTheNearestSegment) {
  sm::Plan p = straight_plan();
  p.points[0].floor_clearance_mm = 0.0;  // floor at z = 300 under x = 400
  p.points[1].floor_clearance_mm = 2.0;  // floor at z = 298 under x = 402
  sm::PlanGeometry g(p);
  const auto q = g.floor_at({401.0, 0.5, 299.5});
  EXPECT_NEAR(q.lateral_distance_mm, 0.5, 1e-9);
  EXPECT_NEAR(q.height_above_floor_mm, 299.5 - 299.0, 1e-9);  // halfway: floor at 299
  EXPECT_NEAR(g.corridor_distance_mm({401.0, 0.5, 299.5}), std::hypot(0.5, 0.5), 1e-9);
}

TEST(PlanGeometry, TiltedUpDirectionMeasuresClearanceAlongIt) {
  sm::Plan p = straight_plan();
  const Eigen::Vector3d up = Eigen::Vector3d(0, 1, 1).normalized();
  p.up_direction_robot = up;
  sm::PlanGeometry g(p);
  // A tip exactly at the floor point of waypoint 5: zero height; 0.3 mm along -up: -0.3.
  const Eigen::Vector3d floor5 = Eigen::Vector3d(410, 0, 300) - 1.0 * up;
  EXPECT_NEAR(g.floor_at(floor5).height_above_floor_mm, 0.0, 1e-9);
  EXPECT_NEAR(g.floor_at(floor5 - 0.3 * up).height_above_floor_mm, -0.3, 1e-9);
}

TEST(PlanGeometry, OverlappingLayersUseTheHighestFloor) {
  sm::Plan p = straight_plan();
  // A second layer straight below the first whose waypoints claim a lower floor.
  for (int i = 10; i >= 0; --i) {
    sm::PlanPoint w;
    w.tip_robot_mm = Eigen::Vector3d(400.0 + 2.0 * i, 0.0, 299.5);
    w.floor_clearance_mm = 1.5;  // floor 298
    p.points.push_back(w);
  }
  sm::PlanGeometry g(p);
  EXPECT_NEAR(g.floor_at({405, 0, 299.2}).height_above_floor_mm, 0.2, 1e-9);
}

// ------------------------------------------------------------------------------ latch
TEST(SafetyRules, StartsNotArmedAndRefusesToArmWithoutStateOrRegistration) {
  Rig r;
  EXPECT_FALSE(r.rules->armed());
  auto res = r.rules->rearm(r.now);
  EXPECT_FALSE(res.armed);
  EXPECT_EQ(res.reason, "no RobotState received yet");
  r.step({400, 0, 300});
  res = r.rules->rearm(r.now);
  EXPECT_FALSE(res.armed);
  EXPECT_EQ(res.reason, "no valid Registration");
  r.registration();
  EXPECT_TRUE(r.rules->rearm(r.now).armed);
}

TEST(SafetyRules, AViolationLatchesNotArmedAndRearmOnlyWhenTheConditionIsGone) {
  Rig r;
  r.armed_with_plan();
  auto v = r.step(kOnPath, kFeed, 80.0, true);  // force above 60 N
  ASSERT_TRUE(has_rule(v, sm::rule::kForce));
  EXPECT_EQ(v.front().action, sm::StopAction::StopAndPowerOff);
  EXPECT_FALSE(r.rules->armed());
  // Same cause again: latched, not reported twice.
  EXPECT_FALSE(has_rule(r.step(kOnPath, {}, 80.0), sm::rule::kForce));
  EXPECT_FALSE(r.rules->rearm(r.now).armed) << "force still above the limit";
  r.step(kOnPath, {}, 5.0);
  EXPECT_FALSE(r.rules->armed()) << "the latch must not clear by itself";
  EXPECT_TRUE(r.rules->rearm(r.now).armed);
  // After a re-arm the same rule fires again.
  EXPECT_TRUE(has_rule(r.step(kOnPath, kFeed, 80.0, true), sm::rule::kForce));
}

TEST(SafetyRules, MotionWhileNotArmedIsStoppedRepeatedlyButRateLimited) {
  Rig r;
  r.rules->on_plan(straight_plan(), r.now);
  r.registration();
  auto v = r.step(kOnPath, kFeed, 0, true);
  EXPECT_TRUE(has_rule(v, sm::rule::kMotionNotArmed));
  EXPECT_FALSE(has_rule(r.step(kOnPath, kFeed, 0, true), sm::rule::kMotionNotArmed))
      << "2 ms later: rate-limited";
  for (int i = 0; i < 48; ++i) r.step(kOnPath, kFeed, 0, true);  // up to 98 ms after the first
  EXPECT_TRUE(has_rule(r.step(kOnPath, kFeed, 0, true), sm::rule::kMotionNotArmed))
      << "after stop_repeat_ms again";
}

// ------------------------------------------------------------------------------ R1
TEST(SafetyRules, R1_StateMissingForMoreThanTwoPeriods) {
  Rig r;
  r.armed_with_plan();
  r.now += 4 * kMs;  // exactly 2 periods: not yet
  EXPECT_TRUE(r.rules->tick(r.now).empty());
  r.now += 1 * kMs;
  auto v = r.rules->tick(r.now);
  ASSERT_TRUE(has_rule(v, sm::rule::kStateMissing));
  EXPECT_NEAR(v.front().values[0], 5.0, 1e-9);  // ms since the last state
  EXPECT_FALSE(r.rules->armed());
}

TEST(SafetyRules, R1_DisconnectedStreamAndDeadlineMissCountAsMissingState) {
  Rig a;
  a.armed_with_plan();
  auto s = a.state(kOnPath);
  s.connected = false;
  EXPECT_TRUE(has_rule(a.rules->on_robot_state(s), sm::rule::kStateMissing));
  EXPECT_FALSE(a.rules->rearm(a.now).armed);

  Rig b;
  b.armed_with_plan();
  EXPECT_TRUE(has_rule(b.rules->on_state_deadline_missed(b.now), sm::rule::kStateMissing));
}

TEST(SafetyRules, R1_WatchedComponentHeartbeatLostOrFaulted) {
  sm::Thresholds t;
  t.watched_components = {"robot", "tracker"};
  Rig r(t);
  r.rules->on_heartbeat({r.now, "robot", false});
  r.rules->on_heartbeat({r.now, "tracker", false});
  r.armed_with_plan();  // 2 ms after the heartbeats
  r.now += 996 * kMs;
  r.rules->on_heartbeat({r.now, "tracker", false});
  EXPECT_FALSE(has_rule(r.rules->tick(r.now), sm::rule::kComponentLost)) << "998 ms: alive";
  r.now += 3 * kMs;
  auto v = r.rules->tick(r.now);
  ASSERT_TRUE(has_rule(v, sm::rule::kComponentLost));
  for (const auto& x : v) {
    if (x.rule == sm::rule::kComponentLost) {
      EXPECT_NE(x.message.find("robot"), std::string::npos) << x.message;
    }
  }

  Rig f(t);
  f.rules->on_heartbeat({f.now, "robot", false});
  f.rules->on_heartbeat({f.now, "tracker", false});
  f.armed_with_plan();
  EXPECT_TRUE(has_rule(f.rules->on_heartbeat({f.now, "tracker", true}), sm::rule::kComponentLost));
}

// ------------------------------------------------------------------------------ R2
TEST(SafetyRules, R2_TipBelowTheMarginLiftedFloor) {
  Rig r;
  r.armed_with_plan();
  EXPECT_FALSE(has_rule(r.step({410, 0, 299.01}, kFeed, 0, true), sm::rule::kBelowFloor))
      << "0.01 mm above the floor";
  auto v = r.step({410, 0, 298.9}, kFeed, 0, true);
  ASSERT_TRUE(has_rule(v, sm::rule::kBelowFloor));
  EXPECT_EQ(v.front().action, sm::StopAction::StopAndPowerOff);
  EXPECT_NEAR(v.front().values[0], -0.1, 1e-6);
}

TEST(SafetyRules, R2_OutsideTheCorridorDuringMotionAfterReachingThePath) {
  Rig r;
  r.armed_with_plan();
  // The approach from far away does not trip the corridor (the path was not reached yet).
  EXPECT_FALSE(has_rule(r.step({400, 0, 320}, kFeed, 0, true), sm::rule::kOutsideCorridor));
  EXPECT_FALSE(has_rule(r.step({404, 1.9, 300}, kFeed, 0, true), sm::rule::kOutsideCorridor))
      << "1.9 mm: inside";
  auto v = r.step({406, 2.2, 300}, kFeed, 0, true);
  ASSERT_TRUE(has_rule(v, sm::rule::kOutsideCorridor));
  EXPECT_NEAR(v.front().values[0], 2.2, 1e-6);
}

// ------------------------------------------------------------------------------ R3
TEST(SafetyRules, R3_SpeedAboveThePlansVmaxWithTolerance) {
  Rig r;
  r.armed_with_plan();
  // limit = 10 * 1.1 + 0.5 = 11.5 mm/s
  EXPECT_FALSE(has_rule(r.step(kOnPath, {11.4, 0, 0}, 0, true), sm::rule::kTcpSpeed));
  auto v = r.step(kOnPath, {11.6, 0, 0}, 0, true);
  ASSERT_TRUE(has_rule(v, sm::rule::kTcpSpeed));
  EXPECT_NEAR(v.front().values[1], 11.5, 1e-9);
}

TEST(SafetyRules, R3_ForceAboveTheLimit) {
  Rig r;
  r.armed_with_plan();
  EXPECT_FALSE(has_rule(r.step(kOnPath, kFeed, 59.0, true), sm::rule::kForce));
  EXPECT_TRUE(has_rule(r.step(kOnPath, kFeed, 61.0, true), sm::rule::kForce));
}

TEST(SafetyRules, R3_ForceRisingTooFast) {
  sm::Thresholds t;
  t.force_rate_limit_n_s = 1000.0;  // over a 10 ms window
  Rig r(t);
  r.armed_with_plan();
  // 800 N/s for 20 ms: fine.
  double f = 0;
  for (int i = 0; i < 10; ++i) {
    f += 1.6;
    ASSERT_FALSE(has_rule(r.step(kOnPath, kFeed, f, true), sm::rule::kForceRate)) << i;
  }
  // 1500 N/s: 3 N per 2 ms period; fires within one window.
  bool fired = false;
  for (int i = 0; i < 6 && !fired; ++i) {
    f += 3.0;
    fired = has_rule(r.step(kOnPath, kFeed, f, true), sm::rule::kForceRate);
  }
  EXPECT_TRUE(fired);
  EXPECT_LT(f, 60.0) << "must fire on the rate, before the absolute limit";
}

// ------------------------------------------------------------------------------ R4
sm::ToolSample tool(std::int64_t t, const std::string& id, bool visible,
                    Eigen::Vector3d p = Eigen::Vector3d(50, 20, 0),
                    Eigen::Quaterniond q = Eigen::Quaterniond::Identity()) {
  sm::ToolSample s;
  s.t_ns = t;
  s.tool_id = id;
  s.visible = visible;
  s.relative_valid = visible;
  s.p_tool_in_base_mm = {p.x(), p.y(), p.z()};
  s.q_base_tool_wxyz = {q.w(), q.x(), q.y(), q.z()};
  s.rms_error_mm = 0.1;
  return s;
}

TEST(SafetyRules, R4_TrackedMarkerInvisibleOrStaleDuringMotion) {
  sm::Thresholds t;
  t.tracked_tools = {"M_B"};
  Rig r(t);
  r.rules->on_tool_pose(tool(r.now, "M_B", true));
  r.armed_with_plan();
  EXPECT_TRUE(r.rules->on_tool_pose(tool(r.now, "M_B", false)).empty())
      << "at rest an occlusion is no stop";
  r.rules->on_tool_pose(tool(r.now, "M_B", true));
  auto v = r.rules->on_tool_pose(tool(r.now, "M_B", true));
  EXPECT_TRUE(v.empty());
  r.step(kOnPath, kFeed, 0, true);
  v = r.rules->on_tool_pose(tool(r.now, "M_B", false));
  EXPECT_TRUE(has_rule(v, sm::rule::kMarkerMissing));

  Rig s(t);
  s.rules->on_tool_pose(tool(s.now, "M_B", true));
  s.armed_with_plan();
  for (int i = 0; i < 70; ++i)
    ASSERT_FALSE(has_rule(s.step(kOnPath, kFeed, 0, true), sm::rule::kMarkerMissing)) << i;
  // 72 * 2 = 144 ms old so far; 150 ms is the limit.
  bool fired = false;
  for (int i = 0; i < 5 && !fired; ++i)
    fired = has_rule(s.step(kOnPath, kFeed, 0, true), sm::rule::kMarkerMissing);
  EXPECT_TRUE(fired);
}

TEST(SafetyRules, R4_RegistrationMarkerMovedRelativeToTheBaseInvalidatesTheRegistration) {
  sm::Thresholds single;
  single.marker_shift_frames = 1;  // the thresholds frame by frame; averaging is tested below
  Rig r(single);
  r.rules->on_tool_pose(tool(r.now, "M_R", true, {50, 20, 0}));
  r.armed_with_plan();  // registration taken with M_R at (50, 20, 0) in N
  EXPECT_TRUE(r.rules->on_tool_pose(tool(r.now, "M_R", true, {50.9, 20, 0})).empty())
      << "0.9 mm: within 1 mm";
  EXPECT_TRUE(r.rules
                  ->on_tool_pose(tool(r.now, "M_R", true, {50, 20, 0},
                                      Eigen::Quaterniond(Eigen::AngleAxisd(
                                          0.9 * M_PI / 180, Eigen::Vector3d::UnitX()))))
                  .empty());
  auto v = r.rules->on_tool_pose(tool(r.now, "M_R", true, {52, 20, 0}));
  ASSERT_TRUE(has_rule(v, sm::rule::kMarkerShift));
  EXPECT_NEAR(v.front().values[0], 2.0, 1e-9);
  // Moving it back does not restore the registration: only a new Registration does.
  r.rules->on_tool_pose(tool(r.now, "M_R", true, {50, 20, 0}));
  EXPECT_EQ(r.rules->rearm(r.now).reason, "registration reg-1 invalidated by a marker shift");
  r.registration("reg-1");
  EXPECT_TRUE(r.rules->rearm(r.now).armed);

  Rig q(single);
  q.rules->on_tool_pose(tool(q.now, "M_R", true));
  q.armed_with_plan();
  EXPECT_TRUE(has_rule(
      q.rules->on_tool_pose(
          tool(q.now, "M_R", true, {50, 20, 0},
               Eigen::Quaterniond(Eigen::AngleAxisd(1.5 * M_PI / 180, Eigen::Vector3d::UnitY())))),
      sm::rule::kMarkerShift));
}

TEST(SafetyRules, R4_TrackerNoiseDoesNotLookLikeAShiftButTwoMillimetresDo) {
  // Vicra-like noise: 0.25 mm RMS per marker, so ~0.2 mm per axis on the relative position.
  Rig r;
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 0.2);
  auto noisy = [&](double x) { return Eigen::Vector3d(x + n(rng), 20 + n(rng), n(rng)); };
  r.rules->on_tool_pose(tool(r.now, "M_R", true, noisy(50)));
  r.armed_with_plan();
  for (int i = 0; i < 400; ++i) {
    const auto v = r.rules->on_tool_pose(tool(r.now, "M_R", true, noisy(50)));
    ASSERT_FALSE(has_rule(v, sm::rule::kMarkerShift))
        << "frame " << i << ": noise alone crossed the limit";
  }
  int frames = 0;
  bool fired = false;
  while (!fired && frames < 20) {
    ++frames;
    fired = has_rule(r.rules->on_tool_pose(tool(r.now, "M_R", true, noisy(52))),
                     sm::rule::kMarkerShift);
  }
  EXPECT_TRUE(fired);
  EXPECT_LE(frames, 10) << "a 2 mm shift took " << frames << " frames";
}

// ------------------------------------------------------------------------------ R5
TEST(SafetyRules, R5_NonFiniteOrOutOfRangeRobotState) {
  Rig r;
  r.armed_with_plan();
  auto s = r.state(kOnPath);
  s.tcp_position_m[1] = kNaN;
  auto v = r.rules->on_robot_state(s);
  ASSERT_TRUE(has_rule(v, sm::rule::kBadInput));
  EXPECT_FALSE(r.rules->armed());
  EXPECT_EQ(r.rules->rearm(r.now).reason, "the latest RobotState is not valid")
      << "older good samples are still fresh";
  // A NaN sample never counts as fresh state.
  r.now += 10 * kMs;
  EXPECT_TRUE(has_rule(r.rules->tick(r.now), sm::rule::kStateMissing));

  for (int which = 0; which < 5; ++which) {
    Rig q;
    q.armed_with_plan();
    auto x = q.state(kOnPath);
    if (which == 0) x.tcp_position_m = {2.0, 0, 0};  // 2 m from the base
    if (which == 1) x.tcp_speed_m_s[0] = 5.0;        // 5 m/s
    if (which == 2) x.tcp_force_n[0] = 5000.0;
    if (which == 3) x.robot_mode = 42;
    if (which == 4) x.joint_positions_rad[3] = 20.0;
    EXPECT_TRUE(has_rule(q.rules->on_robot_state(x), sm::rule::kBadInput)) << which;
  }
}

TEST(SafetyRules, R5_BadPlanToolPoseOrRegistration) {
  Rig r;
  r.armed_with_plan();
  auto p = straight_plan("plan-bad");
  p.points[3].tip_robot_mm.y() = kNaN;
  EXPECT_TRUE(has_rule(r.rules->on_plan(p, r.now), sm::rule::kBadInput));
  EXPECT_FALSE(r.rules->plan_active()) << "a refused plan leaves no plan active";

  Rig u;
  u.armed_with_plan();
  auto p2 = straight_plan();
  p2.up_direction_robot = {0, 0, 2};
  EXPECT_TRUE(has_rule(u.rules->on_plan(p2, u.now), sm::rule::kBadInput));

  Rig t;
  t.armed_with_plan();
  auto pose = tool(t.now, "M_B", true);
  pose.q_base_tool_wxyz[0] = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(has_rule(t.rules->on_tool_pose(pose), sm::rule::kBadInput));

  Rig g;
  g.armed_with_plan();
  sm::RegistrationSample reg;
  reg.registration_id = "reg-2";
  reg.valid = true;
  reg.numbers = {1, kNaN};
  EXPECT_TRUE(has_rule(g.rules->on_registration(reg, g.now), sm::rule::kBadInput));
}

// ------------------------------------------------------------------------------ R6
TEST(SafetyRules, R6_ProgramWhoseHashIsNotTheActiveVerifiedPlan) {
  Rig r;
  r.armed_with_plan();
  EXPECT_TRUE(r.rules->on_program(program_of("prog-1", "plan-1"), r.now).empty());
  auto v = r.rules->on_program(program_of("prog-2", "forged"), r.now);
  ASSERT_TRUE(has_rule(v, sm::rule::kProgramNotVerifiedPlan));

  Rig u;  // an unverified plan is never active
  auto p = straight_plan();
  p.verified = false;
  u.rules->on_plan(p, u.now);
  u.registration();
  EXPECT_TRUE(has_rule(u.rules->on_program(program_of("prog-1", "plan-1"), u.now),
                       sm::rule::kProgramNotVerifiedPlan));
}

// The planner's refusal (no hash, no geometry) is no plan: nothing may run after it, but at rest
// there is nothing to stop (no false stop on the console); while the arm runs the plan it
// replaced, the arm is stopped.
TEST(SafetyRules, R6_APlannersRefusalLeavesNoPlanAndStopsOnlyAMovingArm) {
  auto refusal = straight_plan();
  refusal.verified = false;
  refusal.plan_hash.clear();
  refusal.up_direction_robot = Eigen::Vector3d::Zero();  // the planner never got that far

  Rig idle;
  idle.armed_with_plan();
  EXPECT_TRUE(idle.rules->on_plan(refusal, idle.now).empty());
  EXPECT_TRUE(idle.rules->armed());
  EXPECT_TRUE(has_rule(idle.rules->on_program(program_of("prog-1", "plan-1"), idle.now),
                       sm::rule::kProgramNotVerifiedPlan));

  Rig moving;
  moving.armed_with_plan();
  ASSERT_TRUE(moving.rules->on_program(program_of("prog-1", "plan-1"), moving.now).empty());
  moving.step(kOnPath, kFeed, 0.0, /*running=*/true);
  const auto v = moving.rules->on_plan(refusal, moving.now);
  ASSERT_TRUE(has_rule(v, sm::rule::kProgramNotVerifiedPlan));
  EXPECT_NE(v.front().message.find("refused"), std::string::npos) << v.front().message;
}

// The right hash on a script that does not run the plan: the monitor decodes the script
// itself and refuses it, naming the move, before anything moves.
TEST(SafetyRules, R6_AScriptAlteredUnderTheRightHashIsRefused) {
  const auto refused = [](const sm::Program& prog, const std::string& says) {
    Rig r;
    r.armed_with_plan();
    const auto v = r.rules->on_program(prog, r.now);
    ASSERT_TRUE(has_rule(v, sm::rule::kProgramDiffersFromPlan)) << "accepted: " << says;
    EXPECT_NE(v.front().message.find(says), std::string::npos) << v.front().message;
    EXPECT_FALSE(r.rules->armed());
  };
  auto moved = straight_plan();
  moved.points[3].tip_robot_mm.z() -= 0.5;  // half a millimetre deeper at one waypoint
  refused(program_of("p", "plan-1", moved), "move 3 goes to");
  auto faster = straight_plan();
  faster.points[7].speed_mm_s = 9.0;  // under v_max, over its waypoint's speed
  refused(program_of("p", "plan-1", faster), "move 7 at 9.0000 mm/s");
  auto longer = straight_plan();
  longer.points.push_back(longer.points.back());
  longer.points.back().tip_robot_mm.z() -= 5;
  refused(program_of("p", "plan-1", longer), "more moves than the plan's 11");
  auto shorter = straight_plan();
  shorter.points.pop_back();
  refused(program_of("p", "plan-1", shorter), "10 moves, the plan 11");
  auto tilted = straight_plan();
  tilted.up_direction_robot = Eigen::Vector3d(0.1, 0, 1).normalized();  // about 5.7 degrees
  refused(program_of("p", "plan-1", tilted), "tilts the tool");
  refused({"p", "plan-1", "def x():\n  movej([0,0,0,0,0,0])\nend\n"}, "does not parse");
  // The adapter now holds the refused program for the plan: no re-arm until the plan's own
  // program replaces it.
  Rig h;
  h.armed_with_plan();
  h.rules->on_program(program_of("tampered", "plan-1", moved), h.now);
  const auto held = h.rules->rearm(h.now);
  EXPECT_FALSE(held.armed);
  EXPECT_NE(held.reason.find("does not run it (tampered)"), std::string::npos) << held.reason;
  EXPECT_TRUE(h.rules->on_program(program_of("genuine", "plan-1"), h.now).empty());
  EXPECT_TRUE(h.rules->rearm(h.now).armed);
  // Untouched, the same check passes: the refusals above are the edits, not the check.
  EXPECT_EQ(sm::program_mismatch(straight_plan(), script_of(straight_plan())), "");
}

// With the bit's calibration received, the program's set_tcp must be the TCP it implies: the
// ball's centre + r_b along +z_E, or the calibrated edge itself.
TEST(SafetyRules, R6_AProgramWhoseTcpIsNotTheCalibratedOneIsRefused) {
  const auto calibrated = [](const std::string& point, const Eigen::Vector3d& at) {
    sm::CalibrationSample c;
    c.tool_id = "bit";
    c.accepted = true;
    c.point = point;
    c.point_flange_mm = at;
    return c;
  };
  Rig r;
  r.armed_with_plan();
  EXPECT_TRUE(r.rules->on_calibration(calibrated("ball_centre", {0, 0, 180}), r.now).empty());
  EXPECT_TRUE(r.rules->on_program(program_of("p", "plan-1"), r.now).empty());  // 180 + 1.5
  sm::Program off{"p2", "plan-1", script_of(straight_plan(), Eigen::Vector3d(0, 0, 183.0))};
  const auto v = r.rules->on_program(off, r.now);
  ASSERT_TRUE(has_rule(v, sm::rule::kProgramDiffersFromPlan));
  EXPECT_NE(v.front().message.find("the bit's calibration gives"), std::string::npos)
      << v.front().message;

  Rig e;  // calibrated at the bit's edge: the TCP is that point
  e.armed_with_plan();
  e.rules->on_calibration(calibrated("ball_edge", {0, 0, 181.5}), e.now);
  EXPECT_TRUE(e.rules->on_program(program_of("p", "plan-1"), e.now).empty());

  Rig n;  // no calibration (a fixed planner.tcp_offset_mm): the TCP is not checked
  n.armed_with_plan();
  EXPECT_TRUE(n.rules->on_program(off, n.now).empty());
  // A probe's tip is not the bit's calibration, and a refused one withdraws it.
  n.rules->on_calibration(calibrated("probe_tip", {0, 0, 160}), n.now);
  EXPECT_TRUE(n.rules->on_program(off, n.now).empty());
  auto refused = calibrated("ball_centre", {0, 0, 180});
  refused.accepted = false;
  e.rules->on_calibration(refused, e.now);
  EXPECT_TRUE(e.rules->on_program(off, e.now).empty());
}

// The straight plan's box as the sampler found it: a 3 x 11 grid of lights 2 mm apart under
// the path (y = -2, 0, 2 mm), the lower surface at lower_z(x); margin 0.5 mm.
sm::SampledSurface sampled_under_straight_plan(double (*lower_z)(double)) {
  sm::SampledSurface s;
  s.box_id = "box-1";
  s.rows = 3;
  s.cols = 11;
  for (std::uint32_t r = 0; r < s.rows; ++r) {
    for (std::uint32_t c = 0; c < s.cols; ++c) {
      const double x = 400.0 + 2.0 * c;
      s.pairs.push_back({r, c, true, Eigen::Vector3d(x, -2.0 + 2.0 * r, lower_z(x))});
    }
  }
  return s;
}
double flat_lower(double) { return 298.5; }  // floor 299 = 1 mm under the tips
double sloped_lower(double x) { return 298.5 + 0.1 * (x - 400.0); }

sm::Plan sampled_plan(double (*lower_z)(double) = flat_lower) {
  auto p = straight_plan();
  p.margin_mm = 0.5;
  for (auto& w : p.points) w.on_bone = true;
  p.sampled = sampled_under_straight_plan(lower_z);
  return p;
}

TEST(DerivedFloor, LinearOnTheGridsTrianglesAndNoneOutsideIt) {
  const auto s = sampled_under_straight_plan(sloped_lower);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  // Between two lights (x = 401, y = 1): the floor is 299.1 there.
  const auto at = [&](const Eigen::Vector3d& tip) {
    const auto h = sm::height_above_derived_floor(s, up, 0.5, tip);
    EXPECT_TRUE(h.has_value()) << tip.transpose();
    return h.value_or(std::nan(""));
  };
  EXPECT_NEAR(at({401, 1, 300.0}), 0.9, 1e-9);
  EXPECT_NEAR(at({401, 1, 299.05}), -0.05, 1e-9);
  EXPECT_NEAR(at({420, 2, 301.0}), 0.0, 1e-9);  // the grid's corner
  EXPECT_FALSE(sm::height_above_derived_floor(s, up, 0.5, {430, 0, 300}).has_value());
  // A miss leaves its triangles out; next to it the nearest hit within half the spacing counts.
  auto holed = s;
  for (auto& p : holed.pairs)
    if (p.row == 1 && p.col == 5) p.lower_hit = false;
  EXPECT_FALSE(sm::height_above_derived_floor(holed, up, 0.5, {410, 0, 300}).has_value());
  const auto beside = sm::height_above_derived_floor(holed, up, 0.5, {408.6, 0.3, 300.0});
  ASSERT_TRUE(beside.has_value());
  EXPECT_NEAR(*beside, 300.0 - (298.5 + 0.8 + 0.5), 1e-9);  // the hit at (408, 0)
}

// A path whose verified flag lies: the planner's own floor clearance says 1 mm, the floor the
// monitor derives from the sampled pairs says otherwise; the path is refused, never active.
TEST(SafetyRules, R6_APathBelowTheFloorTheMonitorDerivesIsRefusedWhateverItsFlagSays) {
  Rig ok;
  EXPECT_TRUE(ok.rules->on_plan(sampled_plan(), ok.now).empty());
  EXPECT_TRUE(ok.rules->plan_active());

  Rig r;
  auto lying = sampled_plan();
  lying.points[5].tip_robot_mm.z() = 298.0;  // 1 mm under the derived floor
  lying.points[5].floor_clearance_mm = 1.0;  // what a faulty verifier claims
  const auto v = r.rules->on_plan(lying, r.now);
  ASSERT_TRUE(has_rule(v, sm::rule::kPathBelowDerivedFloor));
  EXPECT_NE(v.front().message.find("waypoint 5"), std::string::npos) << v.front().message;
  EXPECT_NE(v.front().message.find("1.000 mm below"), std::string::npos) << v.front().message;
  EXPECT_FALSE(r.rules->plan_active());
  r.registration();
  EXPECT_TRUE(has_rule(r.rules->on_program(program_of("p", "plan-1", lying), r.now),
                       sm::rule::kProgramNotVerifiedPlan))
      << "a refused path has no program";

  Rig o;  // a waypoint beyond the sampled box
  auto outside = sampled_plan();
  outside.points.back().tip_robot_mm.x() = 440.0;
  EXPECT_TRUE(has_rule(o.rules->on_plan(outside, o.now), sm::rule::kPathBelowDerivedFloor));

  Rig t;  // within the tolerance (0.02 mm) on a sloped floor: accepted; retracts are not held
  auto sloped = sampled_plan(sloped_lower);
  for (auto& w : sloped.points)
    w.tip_robot_mm.z() = 299.0 + 0.1 * (w.tip_robot_mm.x() - 400.0) - 0.01;
  sloped.points.push_back(sloped.points.back());
  sloped.points.back().tip_robot_mm.x() = 460.0;  // a retract far outside the box
  sloped.points.back().on_bone = false;
  EXPECT_TRUE(t.rules->on_plan(sloped, t.now).empty());
  EXPECT_TRUE(t.rules->plan_active());
}

TEST(SafetyRules, R6_ProgramOrMotionWithoutAValidRegistration) {
  Rig r;
  r.armed_with_plan();
  r.registration("reg-1", false);  // registration withdrawn
  EXPECT_TRUE(has_rule(r.rules->on_program(program_of("prog-1", "plan-1"), r.now),
                       sm::rule::kNoRegistration));

  Rig m;
  m.armed_with_plan();
  m.registration("reg-2", true);  // valid, but the plan was made for reg-1
  EXPECT_TRUE(has_rule(m.step(kOnPath, kFeed, 0, true), sm::rule::kNoRegistration));
}

TEST(SafetyRules, R6_TheRobotRegistrationTourRunsWithoutARegistrationAndAGrindingPlanDoesNot) {
  // The tour: frame R alone, no registration yet (it makes one).
  sm::Plan tour = straight_plan("tour-1");
  tour.registration_id.clear();
  tour.robot_registration_tour = true;
  Rig r;
  r.rules->on_plan(tour, r.now);
  r.step({400, 0, 300});
  const auto armed = r.rules->rearm(r.now);
  ASSERT_TRUE(armed.armed) << armed.reason;
  EXPECT_TRUE(r.rules->on_program(program_of("tour-prog", "tour-1", tour), r.now).empty());
  EXPECT_FALSE(has_rule(r.step(kOnPath, kFeed, 0, true), sm::rule::kNoRegistration));
  // The registration it makes may arrive (invalid, or not yet) while it moves: no stop.
  sm::RegistrationSample reg;
  reg.registration_id = "reg-0";
  reg.valid = false;
  reg.numbers = {1, 0, 0, 0};
  EXPECT_FALSE(has_rule(r.rules->on_registration(reg, r.now), sm::rule::kNoRegistration));
  // Its other rules hold as for any plan: 5 mm beside its line is outside the corridor.
  EXPECT_TRUE(has_rule(r.step(kOnPath + Eigen::Vector3d(0, 5, 0), kFeed, 0, true),
                       sm::rule::kOutsideCorridor));

  // The monitor's own ceiling: a tour faster than max_tour_speed_mm_s is refused as bad input.
  Rig fast;
  sm::Plan quick = tour;
  quick.v_max_mm_s = 80.0;
  EXPECT_TRUE(has_rule(fast.rules->on_plan(quick, fast.now), sm::rule::kBadInput));
  EXPECT_FALSE(fast.rules->plan_active());

  // The same path as a grinding plan without a registration: refused.
  Rig g;
  sm::Plan plan = straight_plan("plan-9");
  g.rules->on_plan(plan, g.now);
  g.step({400, 0, 300});
  EXPECT_FALSE(g.rules->rearm(g.now).armed);
  EXPECT_TRUE(has_rule(g.rules->on_program(program_of("p", "plan-9", plan), g.now),
                       sm::rule::kNoRegistration));
}

TEST(SafetyRules, R6_ATourMayTiltTheToolAsFarAsItSaysAndNoFurtherAGrindingPlanNotAtAll) {
  // A tour whose stations tilt the bit 20 degrees (the touches then calibrate the bit too).
  sm::Plan tour = straight_plan("tour-2");
  tour.registration_id.clear();
  tour.robot_registration_tour = true;
  tour.max_tool_tilt_deg = 20.0;
  auto tilted_script = [&](double tilt_deg) {
    std::vector<lamina::urscript::ScriptWaypoint> w;
    const Eigen::Vector3d down =
        lamina::urscript::tool_rotvec_pointing_down(tour.up_direction_robot);
    const Eigen::Matrix3d R_down = Eigen::AngleAxisd(down.norm(), down.normalized()).matrix();
    for (std::size_t i = 0; i < tour.points.size(); ++i) {
      lamina::urscript::ScriptWaypoint s{tour.points[i].tip_robot_mm, tour.points[i].speed_mm_s,
                                         0.0};
      const double phi = 2.356 * static_cast<double>(i);
      const Eigen::AngleAxisd a(Eigen::AngleAxisd(tilt_deg * M_PI / 180.0,
                                                  Eigen::Vector3d(std::cos(phi), std::sin(phi), 0))
                                    .toRotationMatrix() *
                                R_down);
      s.tool_rotvec_rad = a.axis() * a.angle();
      w.push_back(s);
    }
    lamina::urscript::ProgramOptions o;
    o.tcp_offset_mm = Eigen::Vector3d(0, 0, 181.5);
    o.tool_rotvec_rad = down;
    return lamina::urscript::generate_program(w, o);
  };
  EXPECT_EQ(sm::program_mismatch(tour, tilted_script(20.0)), "");
  const auto too_far = sm::program_mismatch(tour, tilted_script(22.0));
  EXPECT_NE(too_far.find("tilts the tool 22"), std::string::npos) << too_far;
  // The same tilts under a plan that holds one orientation: refused at the first move.
  sm::Plan flat = tour;
  flat.max_tool_tilt_deg = 0;
  EXPECT_NE(sm::program_mismatch(flat, tilted_script(20.0)).find("move 0 tilts"),
            std::string::npos);
  // The monitor's own ceilings on the path itself.
  Rig a;
  EXPECT_FALSE(has_rule(a.rules->on_plan(tour, a.now), sm::rule::kBadInput));
  Rig b;
  sm::Plan steep = tour;
  steep.max_tool_tilt_deg = 35.0;  // above max_tour_tilt_deg (30)
  EXPECT_TRUE(has_rule(b.rules->on_plan(steep, b.now), sm::rule::kBadInput));
  Rig c;
  sm::Plan grinding = straight_plan("plan-tilted");
  grinding.max_tool_tilt_deg = 5.0;  // a grinding plan holds one orientation
  EXPECT_TRUE(has_rule(c.rules->on_plan(grinding, c.now), sm::rule::kBadInput));
}

// ------------------------------------------------------------------------------ robustness
TEST(SafetyRules, RandomGarbageNeverCrashesAndAlwaysEndsNotArmed) {
  std::mt19937_64 rng(12345);
  const double specials[] = {kNaN,
                             std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity(),
                             1e308,
                             -1e308,
                             0.0,
                             -0.0,
                             1e-320};
  auto any = [&]() {
    const auto k = rng() % 10;
    if (k < 8) return specials[k];
    return std::uniform_real_distribution<double>(-1e4, 1e4)(rng);
  };
  Rig r;
  r.armed_with_plan();
  for (int i = 0; i < 20000; ++i) {
    r.now += static_cast<std::int64_t>(rng() % (3 * kMs));
    switch (rng() % 5) {
      case 0: {
        auto s = r.state(kOnPath);
        for (auto& x : s.tcp_position_m) x = any();
        for (auto& x : s.tcp_force_n) x = any();
        s.controller_time_s = any();
        s.robot_mode = static_cast<int>(rng());
        r.rules->on_robot_state(s);
        break;
      }
      case 1: {
        auto t = tool(r.now, (rng() % 2) ? "M_R" : "M_B", rng() % 2, {any(), any(), any()});
        t.q_base_tool_wxyz = {any(), any(), any(), any()};
        r.rules->on_tool_pose(t);
        break;
      }
      case 2: {
        auto p = straight_plan();
        p.up_direction_robot = {any(), any(), any()};
        p.v_max_mm_s = any();
        p.points[rng() % p.points.size()].floor_clearance_mm = any();
        if (rng() % 3 == 0) p.points.clear();
        r.rules->on_plan(p, r.now);
        break;
      }
      case 3:
        r.rules->tick(r.now);
        break;
      default:
        r.rules->rearm(r.now);
        break;
    }
  }
  auto s = r.state(kOnPath);
  s.tcp_force_n[0] = kNaN;
  r.rules->on_robot_state(s);
  EXPECT_FALSE(r.rules->armed());
}

TEST(SafetyRules, NonsenseThresholdsAreRefused) {
  sm::Thresholds t;
  t.robot_period_ms = 0;
  EXPECT_THROW(sm::SafetyRules{t}, lamina::core::InvalidArgument);
  sm::Thresholds u;
  u.corridor_mm = kNaN;
  EXPECT_THROW(sm::SafetyRules{u}, lamina::core::InvalidArgument);
}
