#include "lamina/safety_monitor/rules.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "lamina/core/errors.hpp"
#include "lamina/safety_monitor/derived_floor.hpp"
#include "lamina/safety_monitor/program_check.hpp"

namespace lamina::safety_monitor {

namespace {

constexpr double kPi = 3.14159265358979323846;

bool all_finite(const double* v, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

template <std::size_t N>
bool all_finite(const std::array<double, N>& a) {
  return all_finite(a.data(), N);
}

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(4);
  os << v;
  return os.str();
}

Eigen::Vector3d vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

double ms_to_ns(double ms) { return ms * 1e6; }

// Point-to-segment closest parameter in [0, 1]; a degenerate segment gives 0.
double closest_t(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 < 1e-18) return 0.0;
  return std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
}

// Mean of nearby rigid poses: mean translation, quaternions averaged on one hemisphere and
// normalised (exact enough for the sub-degree spreads of one marker's noise).
Eigen::Isometry3d mean_pose(const std::vector<Eigen::Isometry3d>& poses) {
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector4d q_sum = Eigen::Vector4d::Zero();
  const Eigen::Quaterniond first(poses.front().linear());
  for (const auto& p : poses) {
    t += p.translation();
    Eigen::Quaterniond q(p.linear());
    if (q.dot(first) < 0) q.coeffs() = -q.coeffs();
    q_sum += q.coeffs();
  }
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.translation() = t / static_cast<double>(poses.size());
  m.linear() = Eigen::Quaterniond(q_sum.normalized()).toRotationMatrix();
  return m;
}

}  // namespace

// ------------------------------------------------------------------------------ geometry
PlanGeometry::PlanGeometry(const Plan& plan) : up_(plan.up_direction_robot.normalized()) {
  tips_.reserve(plan.points.size());
  floors_.reserve(plan.points.size());
  for (const auto& p : plan.points) {
    tips_.push_back(p.tip_robot_mm);
    // The margin-lifted floor NLS under this waypoint: its clearance is measured along N_d.
    floors_.push_back(p.tip_robot_mm - p.floor_clearance_mm * up_);
  }
}

PlanGeometry::FloorQuery PlanGeometry::floor_at(const Eigen::Vector3d& tip) const {
  FloorQuery q{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  if (floors_.empty()) return q;
  // Work in the plane perpendicular to up: a floor point "under" the tip is the one whose
  // projection is nearest, whatever its height.
  auto flat = [&](const Eigen::Vector3d& x) -> Eigen::Vector3d { return x - up_.dot(x) * up_; };
  const Eigen::Vector3d p = flat(tip);
  const double tip_h = up_.dot(tip);
  constexpr double kTieMm = 0.05;
  double best_d = std::numeric_limits<double>::infinity();
  double best_floor_h = -std::numeric_limits<double>::infinity();
  const std::size_t n_seg = floors_.size() == 1 ? 1 : floors_.size() - 1;
  for (std::size_t i = 0; i < n_seg; ++i) {
    const Eigen::Vector3d& fa = floors_[i];
    const Eigen::Vector3d& fb = floors_[std::min(i + 1, floors_.size() - 1)];
    const Eigen::Vector3d a = flat(fa), b = flat(fb);
    const double t = closest_t(p, a, b);
    const double d = (p - (a + t * (b - a))).norm();
    const double h = up_.dot(fa) + t * (up_.dot(fb) - up_.dot(fa));
    if (d < best_d - kTieMm) {
      best_d = d;
      best_floor_h = h;
    } else if (d <= best_d + kTieMm) {
      best_d = std::min(best_d, d);
      best_floor_h = std::max(best_floor_h, h);  // overlapping layers: the conservative floor
    }
  }
  q.lateral_distance_mm = best_d;
  q.height_above_floor_mm = tip_h - best_floor_h;
  return q;
}

double PlanGeometry::corridor_distance_mm(const Eigen::Vector3d& tip) const {
  if (tips_.empty()) return std::numeric_limits<double>::infinity();
  if (tips_.size() == 1) return (tip - tips_[0]).norm();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < tips_.size(); ++i) {
    const double t = closest_t(tip, tips_[i], tips_[i + 1]);
    best = std::min(best, (tip - (tips_[i] + t * (tips_[i + 1] - tips_[i]))).norm());
  }
  return best;
}

// ------------------------------------------------------------------------------ rules
SafetyRules::SafetyRules(Thresholds thresholds) : t_(std::move(thresholds)) {
  auto positive = [](double v, const char* name) {
    if (!(std::isfinite(v) && v > 0))
      throw core::InvalidArgument(std::string(name) + " must be > 0, got " + fmt(v));
  };
  positive(t_.robot_period_ms, "robot_period_ms");
  positive(t_.state_timeout_periods, "state_timeout_periods");
  positive(t_.heartbeat_timeout_ms, "heartbeat_timeout_ms");
  positive(t_.corridor_mm, "corridor_mm");
  positive(t_.v_max_without_plan_mm_s, "v_max_without_plan_mm_s");
  positive(t_.force_limit_n, "force_limit_n");
  positive(t_.force_rate_limit_n_s, "force_rate_limit_n_s");
  positive(t_.force_rate_window_ms, "force_rate_window_ms");
  positive(t_.marker_timeout_ms, "marker_timeout_ms");
  positive(t_.marker_shift_mm, "marker_shift_mm");
  positive(t_.marker_rotation_deg, "marker_rotation_deg");
  positive(t_.workspace_radius_m, "workspace_radius_m");
  positive(t_.stop_repeat_ms, "stop_repeat_ms");
  if (!(std::isfinite(t_.floor_tolerance_mm) && t_.floor_tolerance_mm >= 0))
    throw core::InvalidArgument("floor_tolerance_mm must be >= 0");
  if (!(std::isfinite(t_.speed_tolerance_ratio) && t_.speed_tolerance_ratio >= 0))
    throw core::InvalidArgument("speed_tolerance_ratio must be >= 0");
}

std::int64_t SafetyRules::state_timeout_ns() const {
  return static_cast<std::int64_t>(ms_to_ns(t_.state_timeout_periods * t_.robot_period_ms));
}

bool SafetyRules::moving() const {
  if (!last_state_) return false;
  const double speed_mm_s = vec({last_state_->tcp_speed_m_s[0], last_state_->tcp_speed_m_s[1],
                                 last_state_->tcp_speed_m_s[2]})
                                .norm() *
                            1000.0;
  return last_state_->program_running || speed_mm_s > t_.motion_speed_mm_s;
}

void SafetyRules::report(std::vector<Violation>& out, Violation v) {
  if (v.rule == rule::kMotionNotArmed) {
    // Not latched per rule: repeated while the arm keeps moving, but rate-limited, and not in
    // the grace time in which a stop that was just sent is still decelerating the arm.
    if (v.t_ns - last_not_armed_stop_ns_ < static_cast<std::int64_t>(ms_to_ns(t_.stop_repeat_ms)))
      return;
    if (latched_at_ns_ != 0 &&
        v.t_ns - latched_at_ns_ < static_cast<std::int64_t>(ms_to_ns(t_.stop_grace_ms)))
      return;
    last_not_armed_stop_ns_ = v.t_ns;
    out.push_back(std::move(v));
    return;
  }
  // A rule already latched is not reported again until a re-arm: one stop per cause.
  if (!latched_rules_.insert(v.rule).second) return;
  if (armed_) {
    latched_at_ns_ = v.t_ns;
    latch_reason_ = v.rule + ": " + v.message;
  }
  armed_ = false;
  out.push_back(std::move(v));
}

bool SafetyRules::registration_ok(std::string* why) const {
  if (!t_.require_registration) return true;
  // The robot registration's tour makes the registration: it is planned and checked in frame R
  // alone (corridor, speed, force, its own floor under its region), so it needs none.
  if (tour_active()) return true;
  if (!registration_valid_) {
    *why = "no valid Registration";
    return false;
  }
  if (registration_invalidated_) {
    *why = "registration " + registration_id_ + " invalidated by a marker shift";
    return false;
  }
  if (plan_active_ && !plan_.registration_id.empty() && plan_.registration_id != registration_id_) {
    *why = "plan " + plan_.plan_hash + " was made for registration " + plan_.registration_id +
           ", current is " + registration_id_;
    return false;
  }
  return true;
}

std::vector<Violation> SafetyRules::on_robot_state(const RobotSample& s) {
  std::vector<Violation> out;
  const std::int64_t now = s.t_ns;
  // R5: every number finite and physically possible, else the sample is not used at all.
  const double radius_m = vec(s.tcp_position_m).norm();
  const double speed_m_s =
      std::sqrt(s.tcp_speed_m_s[0] * s.tcp_speed_m_s[0] + s.tcp_speed_m_s[1] * s.tcp_speed_m_s[1] +
                s.tcp_speed_m_s[2] * s.tcp_speed_m_s[2]);
  const double force_n = vec(s.tcp_force_n).norm();
  std::string bad;
  std::vector<double> bad_values;
  if (!std::isfinite(s.controller_time_s) || !all_finite(s.tcp_position_m) ||
      !all_finite(s.tcp_rotvec_rad) || !all_finite(s.tcp_speed_m_s) || !all_finite(s.tcp_force_n) ||
      !all_finite(s.tcp_torque_nm) || !all_finite(s.joint_positions_rad) ||
      !all_finite(s.joint_speeds_rad_s)) {
    bad = "non-finite value in RobotState";
    bad_values = {s.tcp_position_m[0], s.tcp_position_m[1], s.tcp_position_m[2],
                  s.tcp_force_n[0],    s.tcp_force_n[1],    s.tcp_force_n[2],
                  s.tcp_speed_m_s[0],  s.controller_time_s};
  } else if (radius_m > t_.workspace_radius_m) {
    bad = "TCP " + fmt(radius_m) + " m from the base, beyond the workspace radius " +
          fmt(t_.workspace_radius_m) + " m";
    bad_values = {radius_m, t_.workspace_radius_m};
  } else if (speed_m_s > t_.max_tcp_speed_m_s) {
    bad = "TCP speed " + fmt(speed_m_s) + " m/s beyond any possible " + fmt(t_.max_tcp_speed_m_s) +
          " m/s";
    bad_values = {speed_m_s, t_.max_tcp_speed_m_s};
  } else if (force_n > t_.max_force_n) {
    bad = "TCP force " + fmt(force_n) + " N beyond the sensor range " + fmt(t_.max_force_n) + " N";
    bad_values = {force_n, t_.max_force_n};
  } else if (s.robot_mode < -1 || s.robot_mode > 8 || s.safety_mode < 0 || s.safety_mode > 13) {
    bad = "robot mode " + std::to_string(s.robot_mode) + " / safety mode " +
          std::to_string(s.safety_mode) + " out of range";
    bad_values = {static_cast<double>(s.robot_mode), static_cast<double>(s.safety_mode)};
  } else {
    for (double q : s.joint_positions_rad) {
      if (std::abs(q) > t_.max_joint_abs_rad) {
        bad = "joint position " + fmt(q) + " rad out of range";
        bad_values = {q, t_.max_joint_abs_rad};
        break;
      }
    }
  }
  last_state_bad_ = !bad.empty();
  if (!bad.empty()) {
    report(out, {rule::kBadInput, StopAction::StopMotion, bad, bad_values, now});
    return out;
  }
  if (!s.connected) {
    // The adapter publishes connected = false while the controller stream is down: the arm is
    // unwatched, which is the same as no state at all.
    state_connected_ = false;
    if (last_state_) {
      report(out, {rule::kStateMissing,
                   StopAction::StopMotion,
                   "the UR5 adapter reports the controller stream down",
                   {static_cast<double>(now - last_state_ns_) * 1e-6},
                   now});
    }
    return out;
  }
  // Controller time going backwards (reconnect, controller restart) breaks rates.
  if (last_state_ && s.controller_time_s < last_state_->controller_time_s) force_history_.clear();
  last_state_ = s;
  last_state_ns_ = now;
  state_connected_ = true;
  const bool in_motion = moving();
  const Eigen::Vector3d tip_mm = vec(s.tcp_position_m) * 1000.0;

  // R3 speed
  const double speed_mm_s = speed_m_s * 1000.0;
  const double v_max = plan_active_ ? plan_.v_max_mm_s : t_.v_max_without_plan_mm_s;
  const double speed_limit = v_max * (1.0 + t_.speed_tolerance_ratio) + t_.speed_tolerance_mm_s;
  if (speed_mm_s > speed_limit) {
    report(
        out,
        {rule::kTcpSpeed,
         StopAction::StopMotion,
         "TCP speed " + fmt(speed_mm_s) + " mm/s above " + fmt(speed_limit) + " mm/s (v_max " +
             fmt(v_max) +
             (plan_active_ ? " of plan " + plan_.plan_hash : std::string(" without a plan")) + ")",
         {speed_mm_s, speed_limit, v_max},
         now});
  }
  // R3 force and its rate of rise, on the controller's own clock (immune to DDS jitter).
  if (force_n > t_.force_limit_n) {
    report(out, {rule::kForce,
                 StopAction::StopAndPowerOff,
                 "TCP force " + fmt(force_n) + " N above " + fmt(t_.force_limit_n) + " N",
                 {force_n, t_.force_limit_n},
                 now});
  }
  force_history_.emplace_back(s.controller_time_s, force_n);
  const double window_s = t_.force_rate_window_ms * 1e-3;
  while (force_history_.size() > 2 && force_history_[1].first <= s.controller_time_s - window_s)
    force_history_.pop_front();
  if (force_history_.size() >= 2) {
    const auto& [t0, f0] = force_history_.front();
    const double dt = s.controller_time_s - t0;
    if (dt >= window_s * 0.5) {
      const double rate = (force_n - f0) / dt;
      if (rate > t_.force_rate_limit_n_s) {
        report(out, {rule::kForceRate,
                     StopAction::StopAndPowerOff,
                     "TCP force rising at " + fmt(rate) + " N/s (from " + fmt(f0) + " to " +
                         fmt(force_n) + " N in " + fmt(dt * 1e3) + " ms), above " +
                         fmt(t_.force_rate_limit_n_s) + " N/s",
                     {rate, t_.force_rate_limit_n_s, f0, force_n, dt},
                     now});
      }
    }
  }
  // R2 floor: wherever the floor under the tip is known (the tip within the corridor's width of
  // the path, laterally), moving or not.
  if (plan_active_ && !geometry_.empty()) {
    const auto fq = geometry_.floor_at(tip_mm);
    if (fq.lateral_distance_mm <= t_.corridor_mm &&
        fq.height_above_floor_mm < -t_.floor_tolerance_mm) {
      report(out, {rule::kBelowFloor,
                   StopAction::StopAndPowerOff,
                   "tool tip " + fmt(-fq.height_above_floor_mm) +
                       " mm below the margin-lifted floor of plan " + plan_.plan_hash,
                   {fq.height_above_floor_mm, -t_.floor_tolerance_mm, tip_mm.x(), tip_mm.y(),
                    tip_mm.z()},
                   now});
    }
    // R2 corridor: during motion, once the tip has reached the path (the approach move from
    // wherever the arm was is not on the path).
    if (in_motion) {
      const double d = geometry_.corridor_distance_mm(tip_mm);
      if (d <= t_.corridor_mm) corridor_entered_ = true;
      if (corridor_entered_ && d > t_.corridor_mm) {
        report(out, {rule::kOutsideCorridor,
                     StopAction::StopMotion,
                     "tool tip " + fmt(d) + " mm from the path of plan " + plan_.plan_hash +
                         ", corridor " + fmt(t_.corridor_mm) + " mm",
                     {d, t_.corridor_mm, tip_mm.x(), tip_mm.y(), tip_mm.z()},
                     now});
      }
    } else {
      corridor_entered_ = false;
    }
  }
  if (in_motion) {
    std::string why;
    if (!registration_ok(&why))
      report(out, {rule::kNoRegistration, StopAction::StopMotion, "motion with " + why, {}, now});
    check_markers_in_motion(out, now);
    if (!armed_)
      report(out, {rule::kMotionNotArmed,
                   StopAction::StopMotion,
                   "the arm moves while the monitor is not armed (" + latch_reason_ + ")",
                   {speed_mm_s},
                   now});
  }
  return out;
}

void SafetyRules::check_markers_in_motion(std::vector<Violation>& out, std::int64_t now) {
  for (const auto& id : t_.tracked_tools) {
    const auto it = tools_.find(id);
    if (it == tools_.end()) {
      report(out, {rule::kMarkerMissing,
                   StopAction::StopMotion,
                   "marker " + id + " never seen during motion",
                   {},
                   now});
      continue;
    }
    const double age_ms = static_cast<double>(now - it->second.t_ns) * 1e-6;
    if (!it->second.visible) {
      report(out, {rule::kMarkerMissing,
                   StopAction::StopMotion,
                   "marker " + id + " not visible during motion",
                   {age_ms},
                   now});
    } else if (age_ms > t_.marker_timeout_ms) {
      report(out, {rule::kMarkerMissing,
                   StopAction::StopMotion,
                   "marker " + id + " pose " + fmt(age_ms) + " ms old during motion (limit " +
                       fmt(t_.marker_timeout_ms) + " ms)",
                   {age_ms, t_.marker_timeout_ms},
                   now});
    }
  }
}

std::vector<Violation> SafetyRules::on_tool_pose(const ToolSample& s) {
  std::vector<Violation> out;
  const std::int64_t now = s.t_ns;
  if (s.visible) {
    const double qn = std::sqrt(s.q_base_tool_wxyz[0] * s.q_base_tool_wxyz[0] +
                                s.q_base_tool_wxyz[1] * s.q_base_tool_wxyz[1] +
                                s.q_base_tool_wxyz[2] * s.q_base_tool_wxyz[2] +
                                s.q_base_tool_wxyz[3] * s.q_base_tool_wxyz[3]);
    const bool finite = all_finite(s.p_tool_in_base_mm) && all_finite(s.q_base_tool_wxyz) &&
                        std::isfinite(s.rms_error_mm);
    if (!finite || (s.relative_valid && std::abs(qn - 1.0) > 1e-3) || s.rms_error_mm < 0 ||
        vec(s.p_tool_in_base_mm).norm() > 1e4) {
      report(out, {rule::kBadInput,
                   StopAction::StopMotion,
                   "non-finite or out-of-range pose of tool " + s.tool_id,
                   {s.p_tool_in_base_mm[0], s.p_tool_in_base_mm[1], s.p_tool_in_base_mm[2], qn,
                    s.rms_error_mm},
                   now});
      ToolSample missing = s;  // a corrupt pose counts as not seen
      missing.visible = false;
      tools_[s.tool_id] = missing;
      if (moving()) check_markers_in_motion(out, now);
      return out;
    }
  }
  tools_[s.tool_id] = s;
  // R4 shift: the registration marker relative to the base marker, against its pose when the
  // registration was made (both are fixed to the patient; a change invalidates T_NI).
  if (s.tool_id == t_.registration_tool && s.visible && s.relative_valid && registration_valid_) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(s.q_base_tool_wxyz[0], s.q_base_tool_wxyz[1],
                                    s.q_base_tool_wxyz[2], s.q_base_tool_wxyz[3])
                     .normalized()
                     .toRotationMatrix();
    T.translation() = vec(s.p_tool_in_base_mm);
    const std::size_t frames = static_cast<std::size_t>(std::max(1, t_.marker_shift_frames));
    if (reference_pending_ || !T_base_regtool_at_registration_) {
      reference_frames_.push_back(T);
      if (reference_frames_.size() >= frames) {
        T_base_regtool_at_registration_ = mean_pose(reference_frames_);
        reference_frames_.clear();
        recent_frames_.clear();
        reference_pending_ = false;
      }
    } else {
      recent_frames_.push_back(T);
      while (recent_frames_.size() > frames) recent_frames_.pop_front();
    }
    if (T_base_regtool_at_registration_ && recent_frames_.size() >= frames) {
      const Eigen::Isometry3d d =
          T_base_regtool_at_registration_->inverse() *
          mean_pose(std::vector<Eigen::Isometry3d>(recent_frames_.begin(), recent_frames_.end()));
      const double shift_mm = d.translation().norm();
      const double rot_deg = Eigen::AngleAxisd(d.linear()).angle() * 180.0 / kPi;
      if (shift_mm > t_.marker_shift_mm || rot_deg > t_.marker_rotation_deg) {
        registration_invalidated_ = true;
        report(out, {rule::kMarkerShift,
                     StopAction::StopMotion,
                     "marker " + s.tool_id + " moved " + fmt(shift_mm) + " mm / " + fmt(rot_deg) +
                         " deg relative to " + t_.base_tool + " since registration " +
                         registration_id_ + " (limits " + fmt(t_.marker_shift_mm) + " mm, " +
                         fmt(t_.marker_rotation_deg) + " deg)",
                     {shift_mm, t_.marker_shift_mm, rot_deg, t_.marker_rotation_deg},
                     now});
      }
    }
  }
  if (!s.visible && moving()) check_markers_in_motion(out, now);
  return out;
}

std::vector<Violation> SafetyRules::on_plan(const Plan& p, std::int64_t now) {
  std::vector<Violation> out;
  if (!p.verified && p.plan_hash.empty()) {
    // The planner's refusal (no hash, its geometry not computed: e.g. the registration not yet
    // valid): there is no plan, so nothing may run. Not bad input, and with the arm at rest
    // nothing to stop; while the arm moves, what it runs is no longer the plan.
    const bool was_active = plan_active_;
    plan_active_ = false;
    plan_ = Plan{};
    geometry_ = PlanGeometry{};
    bad_program_.clear();
    if (was_active && moving())
      report(out, {rule::kProgramNotVerifiedPlan,
                   StopAction::StopMotion,
                   "the planner refused a plan (registration '" + p.registration_id +
                       "') while the arm runs the one it replaced: no plan stands",
                   {},
                   now});
    return out;
  }
  std::string bad;
  const double up_norm = p.up_direction_robot.norm();
  if (!p.up_direction_robot.allFinite() || std::abs(up_norm - 1.0) > 1e-3) {
    bad = "up_direction_robot not a unit vector (norm " + fmt(up_norm) + ")";
  } else if (!(std::isfinite(p.v_max_mm_s) && p.v_max_mm_s > 0 && p.v_max_mm_s <= 1000.0)) {
    bad = "v_max_mm_s " + fmt(p.v_max_mm_s) + " not in (0, 1000]";
  } else if (p.points.empty()) {
    bad = "no waypoints";
  } else if (p.robot_registration_tour && p.v_max_mm_s > t_.max_tour_speed_mm_s) {
    bad = "a robot registration tour at " + fmt(p.v_max_mm_s) + " mm/s, above the monitor's " +
          fmt(t_.max_tour_speed_mm_s) + " mm/s for tours";
  } else if (!(std::isfinite(p.max_tool_tilt_deg) && p.max_tool_tilt_deg >= 0 &&
               p.max_tool_tilt_deg <= (p.robot_registration_tour ? t_.max_tour_tilt_deg : 0.0))) {
    bad = p.robot_registration_tour
              ? "a robot registration tour tilting the tool " + fmt(p.max_tool_tilt_deg) +
                    " degrees, above the monitor's " + fmt(t_.max_tour_tilt_deg) + " for tours"
              : "a grinding plan tilting the tool " + fmt(p.max_tool_tilt_deg) +
                    " degrees (a plan holds one orientation)";
  } else {
    for (std::size_t i = 0; i < p.points.size(); ++i) {
      const auto& w = p.points[i];
      if (!w.tip_robot_mm.allFinite() || w.tip_robot_mm.norm() > t_.workspace_radius_m * 1000.0 ||
          !(std::isfinite(w.floor_clearance_mm) && w.floor_clearance_mm >= 0)) {
        bad = "waypoint " + std::to_string(i) +
              " non-finite, out of the workspace or with a negative floor clearance";
        break;
      }
      if (p.robot_registration_tour && w.on_bone) {
        bad = "waypoint " + std::to_string(i) + " of a robot registration tour is on bone";
        break;
      }
    }
  }
  if (!bad.empty()) {
    // A broken plan replaces the old one as "the plan": nothing may run until a good one.
    plan_active_ = false;
    plan_ = Plan{};
    geometry_ = PlanGeometry{};
    report(out, {rule::kBadInput,
                 StopAction::StopMotion,
                 "GrindingPath " + p.plan_hash + " refused: " + bad,
                 {},
                 now});
    return out;
  }
  if (p.verified && p.sampled) {
    // The planner's `verified` is its own verdict; the monitor checks the path against the
    // floor it derives from the sampled pairs itself, and a path below it is never active.
    if (const auto below = path_below_derived_floor(p, *p.sampled); !below.empty()) {
      plan_active_ = false;
      plan_ = Plan{};
      geometry_ = PlanGeometry{};
      report(out, {rule::kPathBelowDerivedFloor,
                   StopAction::StopMotion,
                   "GrindingPath " + p.plan_hash + " says verified, but " + below,
                   {},
                   now});
      return out;
    }
  }
  plan_ = p;
  plan_active_ = p.verified;
  geometry_ = PlanGeometry(p);
  bad_program_.clear();
  corridor_entered_ = false;
  return out;
}

std::vector<Violation> SafetyRules::on_program(const Program& p, std::int64_t now) {
  std::vector<Violation> out;
  if (!plan_active_ || p.plan_hash != plan_.plan_hash) {
    report(out, {rule::kProgramNotVerifiedPlan,
                 StopAction::StopMotion,
                 "MotionProgram " + p.program_id + " for plan '" + p.plan_hash +
                     "' is not the active verified plan '" +
                     (plan_active_ ? plan_.plan_hash : std::string("(none)")) + "'",
                 {},
                 now});
  } else if (const auto differs = program_mismatch(plan_, p.script, {}, expected_tcp_mm());
             !differs.empty()) {
    bad_program_ = p.program_id;
    // The right hash on a script that does not run that plan: refused before it can move.
    report(out, {rule::kProgramDiffersFromPlan,
                 StopAction::StopMotion,
                 "MotionProgram " + p.program_id + " does not run plan '" + p.plan_hash +
                     "': " + differs,
                 {},
                 now});
  } else {
    bad_program_.clear();  // the plan's own program replaces the refused one in the adapter
  }
  std::string why;
  if (!registration_ok(&why))
    report(out, {rule::kNoRegistration,
                 StopAction::StopMotion,
                 "MotionProgram " + p.program_id + " with " + why,
                 {},
                 now});
  return out;
}

std::vector<Violation> SafetyRules::on_calibration(const CalibrationSample& c, std::int64_t now) {
  std::vector<Violation> out;
  if (!c.accepted || (c.point != "ball_centre" && c.point != "ball_edge")) {
    calibration_.reset();
    return out;
  }
  if (!c.point_flange_mm.allFinite()) {
    calibration_.reset();
    report(out, {rule::kBadInput,
                 StopAction::StopMotion,
                 "ToolCalibration of " + c.tool_id + " has non-finite values",
                 {},
                 now});
    return out;
  }
  calibration_ = c;
  return out;
}

std::optional<Eigen::Vector3d> SafetyRules::expected_tcp_mm() const {
  if (!calibration_) return std::nullopt;
  // The ball's edge is the tip the program's TCP names; its centre is r_b short of it.
  if (calibration_->point == "ball_edge") return calibration_->point_flange_mm;
  return calibration_->point_flange_mm + plan_.burr_radius_mm * Eigen::Vector3d::UnitZ();
}

std::vector<Violation> SafetyRules::on_registration(const RegistrationSample& r, std::int64_t now) {
  std::vector<Violation> out;
  if (!all_finite(r.numbers.data(), r.numbers.size())) {
    registration_valid_ = false;
    report(out, {rule::kBadInput,
                 StopAction::StopMotion,
                 "Registration " + r.registration_id + " has non-finite values",
                 {},
                 now});
    return out;
  }
  registration_id_ = r.registration_id;
  registration_valid_ = r.valid;
  registration_invalidated_ = false;
  // The marker pose relative to the base is taken from the next sample (or the last one now).
  reference_pending_ = true;
  T_base_regtool_at_registration_.reset();
  reference_frames_.clear();
  recent_frames_.clear();
  if (r.valid) {
    const auto it = tools_.find(t_.registration_tool);
    if (it != tools_.end() && it->second.visible && it->second.relative_valid &&
        now - it->second.t_ns <= static_cast<std::int64_t>(ms_to_ns(t_.marker_timeout_ms))) {
      on_tool_pose(it->second);
    }
  }
  if (!r.valid && moving() && t_.require_registration && !tour_active()) {
    report(out, {rule::kNoRegistration,
                 StopAction::StopMotion,
                 "Registration " + r.registration_id + " not valid during motion",
                 {},
                 now});
  }
  return out;
}

std::vector<Violation> SafetyRules::on_heartbeat(const HeartbeatSample& h) {
  std::vector<Violation> out;
  heartbeats_[h.component] = {h.t_ns, h.faulted};
  if (h.faulted && std::find(t_.watched_components.begin(), t_.watched_components.end(),
                             h.component) != t_.watched_components.end()) {
    report(out, {rule::kComponentLost,
                 StopAction::StopMotion,
                 "component " + h.component + " reports FAULT",
                 {},
                 h.t_ns});
  }
  return out;
}

std::vector<Violation> SafetyRules::on_state_deadline_missed(std::int64_t now) {
  std::vector<Violation> out;
  if (last_state_) {
    report(out, {rule::kStateMissing,
                 StopAction::StopMotion,
                 "RobotState deadline missed (DDS)",
                 {static_cast<double>(now - last_state_ns_) * 1e-6},
                 now});
  }
  return out;
}

std::vector<Violation> SafetyRules::tick(std::int64_t now) {
  std::vector<Violation> out;
  if (first_tick_ns_ < 0) first_tick_ns_ = now;
  if (last_state_ && state_connected_ && now - last_state_ns_ > state_timeout_ns()) {
    const double age_ms = static_cast<double>(now - last_state_ns_) * 1e-6;
    report(out, {rule::kStateMissing,
                 StopAction::StopMotion,
                 "no RobotState for " + fmt(age_ms) + " ms (limit " +
                     fmt(static_cast<double>(state_timeout_ns()) * 1e-6) + " ms)",
                 {age_ms, static_cast<double>(state_timeout_ns()) * 1e-6},
                 now});
  }
  const auto hb_timeout = static_cast<std::int64_t>(ms_to_ns(t_.heartbeat_timeout_ms));
  for (const auto& name : t_.watched_components) {
    const auto it = heartbeats_.find(name);
    if (it == heartbeats_.end()) {
      if (now - first_tick_ns_ > hb_timeout) {
        report(out, {rule::kComponentLost,
                     StopAction::StopMotion,
                     "no heartbeat ever from component " + name,
                     {},
                     now});
      }
    } else if (now - it->second.first > hb_timeout) {
      const double age_ms = static_cast<double>(now - it->second.first) * 1e-6;
      report(out, {rule::kComponentLost,
                   StopAction::StopMotion,
                   "component " + name + " silent for " + fmt(age_ms) + " ms (limit " +
                       fmt(t_.heartbeat_timeout_ms) + " ms)",
                   {age_ms, t_.heartbeat_timeout_ms},
                   now});
    }
  }
  if (moving()) check_markers_in_motion(out, now);
  return out;
}

std::vector<std::string> SafetyRules::active_conditions(std::int64_t now) const {
  std::vector<std::string> c;
  if (!last_state_) {
    c.push_back("no RobotState received yet");
  } else if (last_state_bad_) {
    c.push_back("the latest RobotState is not valid");
  } else if (!state_connected_) {
    c.push_back("controller stream down");
  } else if (now - last_state_ns_ > state_timeout_ns()) {
    c.push_back("RobotState stale");
  } else {
    const double f = vec(last_state_->tcp_force_n).norm();
    if (f > t_.force_limit_n) c.push_back("TCP force " + fmt(f) + " N above the limit");
    if (plan_active_ && !geometry_.empty()) {
      const auto fq = geometry_.floor_at(vec(last_state_->tcp_position_m) * 1000.0);
      if (fq.lateral_distance_mm <= t_.corridor_mm &&
          fq.height_above_floor_mm < -t_.floor_tolerance_mm)
        c.push_back("tool tip below the floor");
    }
  }
  const auto hb_timeout = static_cast<std::int64_t>(ms_to_ns(t_.heartbeat_timeout_ms));
  for (const auto& name : t_.watched_components) {
    const auto it = heartbeats_.find(name);
    if (it == heartbeats_.end() || now - it->second.first > hb_timeout || it->second.second)
      c.push_back("component " + name + " not alive");
  }
  for (const auto& id : t_.tracked_tools) {
    const auto it = tools_.find(id);
    if (it == tools_.end() || !it->second.visible ||
        now - it->second.t_ns > static_cast<std::int64_t>(ms_to_ns(t_.marker_timeout_ms))) {
      c.push_back("marker " + id + " not tracked");
    }
  }
  std::string why;
  if (!registration_ok(&why)) c.push_back(why);
  // The adapter keeps the last program it got for a plan and runs that one on EXECUTE: while
  // it is one the monitor refused, re-arming would let it run.
  if (plan_active_ && !bad_program_.empty())
    c.push_back("the program held for plan '" + plan_.plan_hash + "' does not run it (" +
                bad_program_ + "); send the plan's own program");
  return c;
}

SafetyRules::RearmResult SafetyRules::rearm(std::int64_t now) {
  const auto conditions = active_conditions(now);
  if (!conditions.empty()) return {false, conditions.front()};
  armed_ = true;
  latched_rules_.clear();
  latch_reason_.clear();
  latched_at_ns_ = 0;
  corridor_entered_ = false;
  return {true, ""};
}

}  // namespace lamina::safety_monitor
