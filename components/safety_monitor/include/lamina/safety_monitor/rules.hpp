// The safety monitor's rule engine: plain C++/Eigen, no DDS. The glue component
// (safety_monitor_component.hpp) feeds it plain structs made from the DDS samples, together
// with the monitor's CLOCK_MONOTONIC time, and turns every Violation it returns into a
// StopCommand and a SafetyEvent. The engine keeps the latched "not armed" state: any violation
// latches it, and only rearm() clears it, and only when no condition is violated any more.
//
// Rules (ids are the `rule` strings of StopCommand / SafetyEvent; thresholds in Thresholds):
//   R1_robot_state_missing   no usable RobotState for > state_timeout_periods * robot_period_ms,
//                            a DDS deadline miss on the state reader, or the adapter reporting
//                            connected = false                                      STOP_MOTION
//   R1_component_lost        a watched component's heartbeat older than heartbeat_timeout_ms,
//                            never seen, or in state FAULT                          STOP_MOTION
//   R2_below_floor           tool tip below the margin-lifted floor of the active plan by more
//                            than floor_tolerance_mm                         STOP_AND_POWER_OFF
//   R2_outside_corridor      during motion, tip farther than corridor_mm from the plan's
//                            tip polyline (after the tip first entered the corridor)   STOP_MOTION
//   R3_tcp_speed             |v_TCP| > v_max * (1 + speed_tolerance_ratio) + speed_tolerance_mm_s
//                            (v_max of the active plan, else v_max_without_plan_mm_s) STOP_MOTION
//   R3_force                 |F_TCP| > force_limit_n                         STOP_AND_POWER_OFF
//   R3_force_rate            d|F|/dt over force_rate_window_ms > force_rate_limit_n_s
//                                                                            STOP_AND_POWER_OFF
//   R4_marker_missing        during motion a tracked tool not VALID or older than
//                            marker_timeout_ms                                      STOP_MOTION
//   R4_marker_shift          registration marker moved relative to the base marker by more than
//                            marker_shift_mm / marker_rotation_deg since registration  STOP_MOTION
//   R5_bad_input             a non-finite or out-of-range value in any input       STOP_MOTION
//   R6_program_not_verified_plan  a MotionProgram whose plan_hash is not the active verified
//                            plan's                                                 STOP_MOTION
//   R6_program_differs_from_plan  a MotionProgram under the active plan's hash whose script,
//                            decoded here, does not run that plan move by move, or sets another
//                            TCP than the bit's calibration implies (program_check.hpp)
//                                                                                   STOP_MOTION
//   R6_path_below_derived_floor  a GrindingPath that says verified while a waypoint lies under
//                            the floor derived from the sampled pairs (derived_floor.hpp)
//                                                                                   STOP_MOTION
//   R6_no_registration       a MotionProgram, or motion, without a valid registration (or one
//                            invalidated by a marker shift, or a plan made for another one);
//                            not while the active plan is the robot registration's tour
//                                                                                   STOP_MOTION
//   motion_while_not_armed   the arm moves while the monitor is not armed (repeated at most
//                            every stop_repeat_ms, not before stop_grace_ms after a latch)
//                                                                                   STOP_MOTION
// Power is cut only where the tool is already where it must not be (below the floor) or the
// bone pushes back harder or faster than planned: a controlled stopl keeps the arm able to
// retract for every other rule.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace lamina::safety_monitor {

namespace rule {
inline constexpr const char* kStateMissing = "R1_robot_state_missing";
inline constexpr const char* kComponentLost = "R1_component_lost";
inline constexpr const char* kBelowFloor = "R2_below_floor";
inline constexpr const char* kOutsideCorridor = "R2_outside_corridor";
inline constexpr const char* kTcpSpeed = "R3_tcp_speed";
inline constexpr const char* kForce = "R3_force";
inline constexpr const char* kForceRate = "R3_force_rate";
inline constexpr const char* kMarkerMissing = "R4_marker_missing";
inline constexpr const char* kMarkerShift = "R4_marker_shift";
inline constexpr const char* kBadInput = "R5_bad_input";
inline constexpr const char* kProgramNotVerifiedPlan = "R6_program_not_verified_plan";
inline constexpr const char* kNoRegistration = "R6_no_registration";
inline constexpr const char* kProgramDiffersFromPlan = "R6_program_differs_from_plan";
inline constexpr const char* kPathBelowDerivedFloor = "R6_path_below_derived_floor";
inline constexpr const char* kMotionNotArmed = "motion_while_not_armed";
}  // namespace rule

enum class StopAction { StopMotion, StopAndPowerOff };

struct Violation {
  std::string rule;
  StopAction action = StopAction::StopMotion;
  std::string message;
  std::vector<double> values;  // what broke the rule, first the measured value, then the limit
  std::int64_t t_ns = 0;       // monitor time (CLOCK_MONOTONIC) of the detection
};

struct Thresholds {
  // R1
  double robot_period_ms = 2.0;  // e-Series 2 ms, CB3 8 ms
  double state_timeout_periods = 2.0;
  double heartbeat_timeout_ms = 1000.0;  // the heartbeat profile's liveliness lease
  std::vector<std::string> watched_components;
  // R2
  double floor_tolerance_mm = 0.0;
  double corridor_mm = 2.0;
  // R3
  double speed_tolerance_ratio = 0.10;
  double speed_tolerance_mm_s = 0.5;
  double v_max_without_plan_mm_s = 20.0;
  // The robot registration's tour: the monitor's own ceiling on its speed (a tour faster than
  // this, or one with a waypoint on bone, is refused as bad input whatever the planner says).
  double max_tour_speed_mm_s = 60.0;
  // ... and on its tilt (a plan that tilts the tool and is not a tour is refused too).
  double max_tour_tilt_deg = 30.0;
  double force_limit_n = 60.0;
  double force_rate_limit_n_s = 3000.0;
  double force_rate_window_ms = 10.0;
  // R4
  std::vector<std::string> tracked_tools;  // must be VALID and fresh during motion
  std::string base_tool = "M_B";
  std::string registration_tool = "M_R";
  double marker_timeout_ms = 150.0;  // 3 periods at 20 Hz
  double marker_shift_mm = 1.0;
  double marker_rotation_deg = 1.0;
  // Both the reference and the current relative pose are means over this many tracker frames:
  // one Vicra frame has 0.25 mm RMS noise per marker (0.35 mm on the difference), so single
  // frames would cross a 1 mm limit by noise alone; 10 frames bring it to 0.11 mm and a real
  // 2 mm shift still shows within half a second at 20 Hz.
  int marker_shift_frames = 10;
  // R5 ranges
  double workspace_radius_m = 1.0;  // UR5 reach 0.85 m
  double max_tcp_speed_m_s = 3.0;   // beyond any UR5 TCP speed: a corrupt value, not a fast arm
  double max_force_n = 1000.0;
  double max_joint_abs_rad = 6.3;  // UR joints turn +-2 pi
  // R6
  bool require_registration = true;
  // Motion and latch
  double motion_speed_mm_s = 0.5;  // |v_TCP| above this (or a running program) is motion
  double stop_repeat_ms = 100.0;
  double stop_grace_ms = 500.0;
};

// RobotState in frame R, UR units (metres, radians, newtons).
struct RobotSample {
  std::int64_t t_ns = 0;  // monitor time at reception
  double controller_time_s = 0;
  std::array<double, 3> tcp_position_m{};
  std::array<double, 3> tcp_rotvec_rad{};
  std::array<double, 6> tcp_speed_m_s{};
  std::array<double, 3> tcp_force_n{};
  std::array<double, 3> tcp_torque_nm{};
  std::array<double, 6> joint_positions_rad{};
  std::array<double, 6> joint_speeds_rad_s{};
  int robot_mode = 7;
  int safety_mode = 1;
  bool program_running = false;
  bool connected = true;
};

// ToolPose: only the part the rules use; pose relative to the base marker (frame N), mm.
struct ToolSample {
  std::int64_t t_ns = 0;
  std::string tool_id;
  bool visible = false;  // status TOOL_VALID
  bool relative_valid = false;
  std::array<double, 3> p_tool_in_base_mm{};
  std::array<double, 4> q_base_tool_wxyz{1, 0, 0, 0};
  double rms_error_mm = 0;
};

struct PlanPoint {
  Eigen::Vector3d tip_robot_mm = Eigen::Vector3d::Zero();
  double floor_clearance_mm = 0;
  double speed_mm_s = 0;  // the waypoint's planned speed (its program's movel may not exceed it)
  bool on_bone = false;   // a cut or transit waypoint (not a retract at the safe height)
};

// The sampler's pairs of one box, their lower points in the robot frame: what the monitor
// derives its own floor from (derived_floor.hpp).
struct SampledPair {
  std::uint32_t row = 0, col = 0;
  bool lower_hit = false;
  Eigen::Vector3d lower_robot_mm = Eigen::Vector3d::Zero();
};
struct SampledSurface {
  std::string box_id;
  std::uint32_t rows = 0, cols = 0;
  std::vector<SampledPair> pairs;
};

struct Plan {
  std::string plan_hash;
  std::string registration_id;
  bool verified = false;
  Eigen::Vector3d up_direction_robot = Eigen::Vector3d::UnitZ();
  double v_max_mm_s = 0;
  double burr_radius_mm = 0;  // r_b: the program's TCP is the ball's centre + r_b along +z_E
  double margin_mm = 0;       // M: the bone left above the lower surface
  std::vector<PlanPoint> points;
  // The robot registration's tour (PATH_ROBOT_REGISTRATION): frame R alone, so no registration
  // is required while it is the active plan (R6_no_registration), and no derived floor.
  bool robot_registration_tour = false;
  // How far its program may tilt the tool from -up at a move (a tour's stations tilt the bit
  // so that the touches find its offset; a grinding plan holds one orientation: 0).
  double max_tool_tilt_deg = 0;
  // The pairs the path was planned on, when the monitor has them: a verified path is then also
  // checked against the floor the monitor derives from them (R6_path_below_derived_floor).
  std::optional<SampledSurface> sampled;
};

struct Program {
  std::string program_id;
  std::string plan_hash;
  std::string script;  // the URScript text: decoded and matched against the plan (program_check)
};

// The bit's latest ToolCalibration: the point it calibrated in the flange frame E and which
// point that is ("ball_centre", or "ball_edge" r_b beyond it along flange +z).
struct CalibrationSample {
  std::string tool_id;
  bool accepted = false;
  std::string point;
  Eigen::Vector3d point_flange_mm = Eigen::Vector3d::Zero();
};

struct RegistrationSample {
  std::string registration_id;
  bool valid = false;
  std::vector<double> numbers;  // every double of the sample (checked for finiteness)
};

struct HeartbeatSample {
  std::int64_t t_ns = 0;
  std::string component;
  bool faulted = false;
};

// Floor and corridor geometry of one plan, precomputed once when it arrives.
class PlanGeometry {
 public:
  PlanGeometry() = default;
  explicit PlanGeometry(const Plan& plan);
  // Height of the tip above the margin-lifted floor, along up (negative: below), taken on the
  // floor segment nearest to the tip in the plane perpendicular to up (linear interpolation of
  // the waypoints' floor points along it; where segments of several layers overlap within
  // 0.05 mm in that plane, the highest floor wins). Also returns that in-plane distance.
  struct FloorQuery {
    double height_above_floor_mm = 0;
    double lateral_distance_mm = 0;
  };
  FloorQuery floor_at(const Eigen::Vector3d& tip_robot_mm) const;
  // 3-D distance from the tip to the polyline through the waypoints' tips.
  double corridor_distance_mm(const Eigen::Vector3d& tip_robot_mm) const;
  bool empty() const { return tips_.empty(); }

 private:
  Eigen::Vector3d up_ = Eigen::Vector3d::UnitZ();
  std::vector<Eigen::Vector3d> tips_, floors_;
};

class SafetyRules {
 public:
  // Throws core::InvalidArgument for thresholds that make no sense (non-positive periods...).
  explicit SafetyRules(Thresholds thresholds);

  std::vector<Violation> on_robot_state(const RobotSample& s);
  std::vector<Violation> on_tool_pose(const ToolSample& s);
  std::vector<Violation> on_plan(const Plan& p, std::int64_t now_ns);
  std::vector<Violation> on_program(const Program& p, std::int64_t now_ns);
  std::vector<Violation> on_registration(const RegistrationSample& r, std::int64_t now_ns);
  // The bit's calibration: from then on a program's set_tcp must be the TCP it implies (without
  // one, as with a fixed planner.tcp_offset_mm, the TCP is not checked). A refused calibration
  // or another point than the burr's withdraws it.
  std::vector<Violation> on_calibration(const CalibrationSample& c, std::int64_t now_ns);
  std::vector<Violation> on_heartbeat(const HeartbeatSample& h);
  // The state reader's DDS deadline was missed.
  std::vector<Violation> on_state_deadline_missed(std::int64_t now_ns);
  // Timeouts (state, heartbeats, markers) and motion while not armed; call every millisecond.
  std::vector<Violation> tick(std::int64_t now_ns);

  struct RearmResult {
    bool armed = false;
    std::string reason;  // why not, when refused
  };
  // Clears the latch when no condition is violated now; refuses with the first one otherwise.
  RearmResult rearm(std::int64_t now_ns);

  bool armed() const { return armed_; }
  const std::string& latch_reason() const { return latch_reason_; }
  bool moving() const;
  bool plan_active() const { return plan_active_; }
  const std::string& active_plan_hash() const { return plan_.plan_hash; }
  const Thresholds& thresholds() const { return t_; }
  // The conditions violated right now (empty: re-arming is allowed).
  std::vector<std::string> active_conditions(std::int64_t now_ns) const;

 private:
  void report(std::vector<Violation>& out, Violation v);
  bool registration_ok(std::string* why) const;
  // The active plan is the robot registration's tour (no registration needed for it).
  bool tour_active() const { return plan_active_ && plan_.robot_registration_tour; }
  std::optional<Eigen::Vector3d> expected_tcp_mm() const;
  void check_markers_in_motion(std::vector<Violation>& out, std::int64_t now_ns);
  std::int64_t state_timeout_ns() const;

  Thresholds t_;
  bool armed_ = false;
  std::string latch_reason_ = "startup: not armed until an operator re-arm";
  std::set<std::string> latched_rules_;
  std::int64_t latched_at_ns_ = 0;
  std::int64_t last_not_armed_stop_ns_ = 0;
  std::int64_t first_tick_ns_ = -1;

  std::optional<RobotSample> last_state_;  // last valid, connected sample
  std::int64_t last_state_ns_ = 0;
  bool state_connected_ = false;
  bool last_state_bad_ = false;  // the latest RobotState failed R5: no re-arm on older good ones
  std::deque<std::pair<double, double>> force_history_;  // (controller time s, |F| N)
  bool corridor_entered_ = false;

  std::map<std::string, ToolSample> tools_;
  std::map<std::string, std::pair<std::int64_t, bool>> heartbeats_;  // name -> (time, faulted)

  Plan plan_;
  std::optional<CalibrationSample> calibration_;
  std::string bad_program_;  // id of the refused program the adapter now holds for the plan
  PlanGeometry geometry_;
  bool plan_active_ = false;

  std::string registration_id_;
  bool registration_valid_ = false;
  bool registration_invalidated_ = false;  // by a marker shift
  bool reference_pending_ = false;
  std::optional<Eigen::Isometry3d> T_base_regtool_at_registration_;
  std::vector<Eigen::Isometry3d>
      reference_frames_;  // the first marker_shift_frames after the registration
  std::deque<Eigen::Isometry3d> recent_frames_;  // the last marker_shift_frames
};

// Finite and within [lo, hi].
inline bool in_range(double v, double lo, double hi) { return v == v && v >= lo && v <= hi; }

}  // namespace lamina::safety_monitor
