#include "lamina/registration/touch_registration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>

#include "lamina/core/errors.hpp"
#include "lamina/registration/rigid.hpp"

namespace lamina::registration {

namespace {

// 20 minutes of 500 Hz RobotState: a session left collecting stops growing here.
constexpr std::size_t kMaxRobotSamples = 600000;
constexpr std::size_t kMaxProbeSamples = 100000;

std::string mm3(const Eigen::Vector3d& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.1f, %.1f, %.1f) mm", p.x(), p.y(), p.z());
  return buf;
}

std::string num(double v, int digits = 2) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

template <class Sample>
std::vector<Sample> by_stamp(std::vector<Sample> v) {
  std::stable_sort(v.begin(), v.end(),
                   [](const Sample& a, const Sample& b) { return a.stamp_ns < b.stamp_ns; });
  return v;
}

}  // namespace

void TouchOptions::validate() const {
  if (min_stations < 3) throw core::InvalidArgument("min_stations must be at least 3");
  auto positive = [](double v, const char* name) {
    if (!(std::isfinite(v) && v > 0))
      throw core::InvalidArgument(std::string(name) + " must be > 0");
  };
  positive(robot_still_speed_mm_s, "robot_still_speed_mm_s");
  positive(robot_still_spread_mm, "robot_still_spread_mm");
  positive(min_dwell_s, "min_dwell_s");
  positive(probe_window_s, "probe_window_s");
  positive(probe_still_rms_mm, "probe_still_rms_mm");
  positive(min_station_separation_mm, "min_station_separation_mm");
  positive(max_station_residual_mm, "max_station_residual_mm");
  positive(max_fre_mm, "max_fre_mm");
  positive(min_tilt_spread_deg, "min_tilt_spread_deg");
  positive(max_bit_sd_mm, "max_bit_sd_mm");
  positive(max_bit_correction_mm, "max_bit_correction_mm");
  if (min_probe_frames < 1) throw core::InvalidArgument("min_probe_frames must be at least 1");
  if (probe_window_s >= min_dwell_s)
    throw core::InvalidArgument("probe_window_s must be shorter than min_dwell_s");
}

Eigen::Matrix3d rotation_from_rotvec(const Eigen::Vector3d& rotvec_rad) {
  const double angle = rotvec_rad.norm();
  return angle < 1e-12 ? Eigen::Matrix3d::Identity()
                       : Eigen::AngleAxisd(angle, rotvec_rad / angle).toRotationMatrix();
}

Eigen::Vector3d ball_centre_from_tcp_mm(const Eigen::Vector3d& tcp_position_mm,
                                        const Eigen::Vector3d& tcp_rotvec_rad,
                                        double burr_radius_mm) {
  return tcp_position_mm - burr_radius_mm * rotation_from_rotvec(tcp_rotvec_rad).col(2);
}

JointTouchFit fit_touches_with_bit(const std::vector<Eigen::Vector3d>& tracker_mm,
                                   const std::vector<Eigen::Vector3d>& robot_mm,
                                   const std::vector<Eigen::Matrix3d>& tool_rotations) {
  const std::size_t n = tracker_mm.size();
  if (n < 4 || robot_mm.size() != n || tool_rotations.size() != n)
    throw core::InvalidArgument("the joint fit needs at least four paired stations");
  JointTouchFit f;
  // Block coordinate descent: each step lowers the same sum of squares (the rigid fit is
  // optimal for a fixed delta, the mean optimal for a fixed T), so it converges; with tilts of
  // 20 degrees the two are coupled by about cos^2(tilt), some tens of steps to 1e-9 mm.
  Eigen::Vector3d delta = Eigen::Vector3d::Zero();
  Points target(n);
  for (int iteration = 0; iteration < 20000; ++iteration) {
    for (std::size_t i = 0; i < n; ++i) target[i] = robot_mm[i] + tool_rotations[i] * delta;
    f.T_robot_tracker = fit_rigid_unchecked(tracker_mm, target);
    Eigen::Vector3d next = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < n; ++i)
      next += tool_rotations[i].transpose() * (f.T_robot_tracker * tracker_mm[i] - robot_mm[i]);
    next /= static_cast<double>(n);
    const double step = (next - delta).norm();
    delta = next;
    if (step < 1e-10) {
      f.converged = true;
      break;
    }
  }
  for (std::size_t i = 0; i < n; ++i) target[i] = robot_mm[i] + tool_rotations[i] * delta;
  f.T_robot_tracker = fit_rigid_unchecked(tracker_mm, target);
  f.bit_correction_flange_mm = delta;
  double squares = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = (f.T_robot_tracker * tracker_mm[i] - target[i]).norm();
    f.residuals_mm.push_back(r);
    squares += r * r;
  }
  f.fre_mm = std::sqrt(squares / static_cast<double>(n));
  f.unit_covariance = joint_touch_unit_covariance(tracker_mm, tool_rotations, f.T_robot_tracker);
  return f;
}

Eigen::Matrix<double, 9, 9> joint_touch_unit_covariance(
    const std::vector<Eigen::Vector3d>& tracker_mm,
    const std::vector<Eigen::Matrix3d>& tool_rotations, const Eigen::Isometry3d& T_robot_tracker) {
  if (tracker_mm.size() != tool_rotations.size())
    throw core::InvalidArgument("one tool rotation per station");
  Eigen::Matrix<double, 9, 9> JtJ = Eigen::Matrix<double, 9, 9>::Zero();
  for (std::size_t i = 0; i < tracker_mm.size(); ++i) {
    const Eigen::Vector3d q = T_robot_tracker.linear() * tracker_mm[i];
    Eigen::Matrix<double, 3, 9> J;
    J.block<3, 3>(0, 0) << 0, q.z(), -q.y(), -q.z(), 0, q.x(), q.y(), -q.x(), 0;  // -[R q]x
    J.block<3, 3>(0, 3).setIdentity();
    J.block<3, 3>(0, 6) = -tool_rotations[i];
    JtJ += J.transpose() * J;
  }
  const Eigen::FullPivLU<Eigen::Matrix<double, 9, 9>> lu(JtJ);
  // Relative threshold: a tour in one orientation leaves a 3-D null space, numerically tiny.
  if (!lu.isInvertible() || lu.rcond() < 1e-12)
    throw core::InvalidArgument("the stations cannot separate the bit's offset from the transform");
  return lu.inverse();
}

Eigen::Matrix3d mean_rotation(const std::vector<Eigen::Matrix3d>& rotations) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const auto& R : rotations) sum += R;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

Eigen::Vector3d ball_centre_from_probe_mm(const Eigen::Isometry3d& T_tracker_probe,
                                          const Eigen::Vector3d& tip_in_probe_mm,
                                          double burr_radius_mm) {
  const double length = tip_in_probe_mm.norm();
  if (!(length > 1e-6)) throw core::InvalidArgument("the probe's tip lies at its marker's origin");
  const Eigen::Vector3d axis = T_tracker_probe.linear() * (tip_in_probe_mm / length);
  return T_tracker_probe * tip_in_probe_mm + burr_radius_mm * axis;
}

TouchRegistration::TouchRegistration(TouchOptions options) : options_(options) {
  options_.validate();
}

void TouchRegistration::add_robot(const RobotBurrSample& s) {
  if (robot_.size() < kMaxRobotSamples && s.ball_centre_robot_mm.allFinite() &&
      std::isfinite(s.tcp_speed_mm_s))
    robot_.push_back(s);
}

void TouchRegistration::add_probe(const ProbeBurrSample& s) {
  if (probe_.size() < kMaxProbeSamples && s.ball_centre_tracker_mm.allFinite()) probe_.push_back(s);
}

std::vector<TouchStation> TouchRegistration::stations(std::size_t* stops_without_touch) const {
  const auto robot = by_stamp(robot_);
  const auto probe = by_stamp(probe_);
  const auto& o = options_;
  std::vector<TouchStation> out;
  std::size_t untouched = 0;
  std::size_t i = 0;
  while (i < robot.size()) {
    if (robot[i].tcp_speed_mm_s >= o.robot_still_speed_mm_s || !robot[i].program_running) {
      ++i;
      continue;
    }
    // A still interval: slow, and never farther than the spread from where it stopped.
    std::size_t j = i;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    while (j < robot.size() && robot[j].tcp_speed_mm_s < o.robot_still_speed_mm_s &&
           robot[j].program_running &&
           (robot[j].ball_centre_robot_mm - robot[i].ball_centre_robot_mm).norm() <=
               o.robot_still_spread_mm) {
      sum += robot[j].ball_centre_robot_mm;
      ++j;
    }
    const std::int64_t t0 = robot[i].stamp_ns, t1 = robot[j - 1].stamp_ns;
    const double still_s = 1e-9 * static_cast<double>(t1 - t0);
    const Eigen::Vector3d robot_mm = sum / static_cast<double>(j - i);
    i = j;
    if (still_s < o.min_dwell_s) continue;
    // The latest window inside the stop where the probe stood still.
    const auto first =
        std::lower_bound(probe.begin(), probe.end(), t0,
                         [](const ProbeBurrSample& p, std::int64_t t) { return p.stamp_ns < t; });
    const auto last =
        std::upper_bound(probe.begin(), probe.end(), t1,
                         [](std::int64_t t, const ProbeBurrSample& p) { return t < p.stamp_ns; });
    const auto window_ns = static_cast<std::int64_t>(o.probe_window_s * 1e9);
    bool found = false;
    for (auto end = last; end != first && !found; --end) {
      const std::int64_t t_end = (end - 1)->stamp_ns;
      auto begin = end;
      while (begin != first && t_end - (begin - 1)->stamp_ns <= window_ns) --begin;
      const auto n = static_cast<std::size_t>(end - begin);
      if (n < o.min_probe_frames) continue;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (auto it = begin; it != end; ++it) mean += it->ball_centre_tracker_mm;
      mean /= static_cast<double>(n);
      double squares = 0;
      for (auto it = begin; it != end; ++it)
        squares += (it->ball_centre_tracker_mm - mean).squaredNorm();
      if (std::sqrt(squares / static_cast<double>(n)) > o.probe_still_rms_mm) continue;
      TouchStation s;
      s.robot_mm = robot_mm;
      s.tool_rotation = robot[j - 1].tool_rotation;
      s.tracker_mm = mean;
      s.robot_still_s = still_s;
      s.probe_frames = n;
      s.stamp_ns = (begin->stamp_ns + t_end) / 2;
      // Back at an earlier station: the later touch replaces it (a surgeon's second try).
      out.erase(std::remove_if(out.begin(), out.end(),
                               [&](const TouchStation& e) {
                                 return (e.robot_mm - robot_mm).norm() <
                                        o.min_station_separation_mm;
                               }),
                out.end());
      out.push_back(s);
      found = true;
    }
    if (!found) ++untouched;
  }
  if (stops_without_touch) *stops_without_touch = untouched;
  return out;
}

TouchResult TouchRegistration::finish() const {
  TouchResult r;
  r.robot_samples = robot_.size();
  r.probe_samples = probe_.size();
  r.stations = stations(&r.stops_without_touch);
  const auto& o = options_;
  const std::size_t n = r.stations.size();
  auto refuse = [&](std::string why) {
    r.accepted = false;
    r.refusal = std::move(why);
    return r;
  };
  if (r.robot_samples == 0) return refuse("no RobotState arrived while collecting");
  if (r.probe_samples == 0)
    return refuse(
        "no probe pose relative to the base marker arrived while collecting (both "
        "markers must be visible, and the probe calibrated)");
  if (n < o.min_stations)
    return refuse(std::to_string(n) + " touched stations, " + std::to_string(o.min_stations) +
                  " needed (" + std::to_string(r.stops_without_touch) +
                  " stops without a still probe on the burr): run the tour again and hold "
                  "the probe still on the burr at each stop");
  Points robot_pts, tracker_pts;
  std::vector<Eigen::Matrix3d> rotations;
  for (const auto& s : r.stations) {
    robot_pts.push_back(s.robot_mm);
    tracker_pts.push_back(s.tracker_mm);
    rotations.push_back(s.tool_rotation);
  }
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b) {
      const double c = std::clamp(rotations[a].col(2).dot(rotations[b].col(2)), -1.0, 1.0);
      r.tilt_spread_deg =
          std::max(r.tilt_spread_deg, std::acos(c) * 180.0 / 3.14159265358979323846);
    }
  const bool with_bit = r.tilt_spread_deg >= o.min_tilt_spread_deg;
  if (!with_bit)
    r.bit_refusal = "the stations' tool axes spread " + num(r.tilt_spread_deg, 1) +
                    " degrees (at least " + num(o.min_tilt_spread_deg, 1) +
                    " needed): the bit's offset cannot be told from the transform "
                    "(planner.tour_tilt_deg)";
  // One fit of a subset: the rigid one, or with the bit when the tilts allow it.
  struct Fit {
    Eigen::Isometry3d T;
    Eigen::Vector3d delta = Eigen::Vector3d::Zero();
    std::vector<double> residuals;
    double fre = 0;
    Eigen::Matrix<double, 9, 9> unit_covariance = Eigen::Matrix<double, 9, 9>::Zero();
  };
  auto fit_of = [&](const Points& ts, const Points& rs,
                    const std::vector<Eigen::Matrix3d>& Rs) -> Fit {
    Fit f;
    if (with_bit) {
      const auto j = fit_touches_with_bit(ts, rs, Rs);
      f.T = j.T_robot_tracker;
      f.delta = j.bit_correction_flange_mm;
      f.residuals = j.residuals_mm;
      f.fre = j.fre_mm;
      f.unit_covariance = j.unit_covariance;
    } else {
      const auto p =
          register_paired_points(ts, rs, {}, "touched points (tracker)", "burr stations (robot)");
      f.T = p.T_target_source;
      f.residuals = p.residuals_mm;
      f.fre = p.fre_mm;
    }
    return f;
  };
  Fit fit;
  try {
    // The stations must fix a transform by themselves (not collinear), with or without the bit.
    register_paired_points(tracker_pts, robot_pts, {}, "touched points (tracker)",
                           "burr stations (robot)");
    fit = fit_of(tracker_pts, robot_pts, rotations);
  } catch (const std::exception& e) {
    return refuse(std::string("the stations cannot fix a transform: ") + e.what());
  }
  r.T_robot_tracker = fit.T;
  r.residuals_mm = fit.residuals;
  r.fre_mm = fit.fre;
  // The worst station against the fit of the others: a touch off the burr stands out there
  // (in the fit of all, it pulls the others towards itself and hides half its error).
  std::size_t worst = 0;
  for (std::size_t k = 1; k < n; ++k)
    if (fit.residuals[k] > fit.residuals[worst]) worst = k;
  if (n > (with_bit ? 5u : 3u)) {
    Points rs, ts;
    std::vector<Eigen::Matrix3d> Rs;
    for (std::size_t k = 0; k < n; ++k)
      if (k != worst) {
        rs.push_back(robot_pts[k]);
        ts.push_back(tracker_pts[k]);
        Rs.push_back(rotations[k]);
      }
    double off = 0;
    try {
      const auto others = fit_of(ts, rs, Rs);
      off = (others.T * tracker_pts[worst] - robot_pts[worst] - rotations[worst] * others.delta)
                .norm();
    } catch (const std::exception&) {
      off = 0;  // the others alone are degenerate: the fit of all decides below
    }
    if (off > o.max_station_residual_mm)
      return refuse("station " + std::to_string(worst + 1) + " (burr at " + mm3(robot_pts[worst]) +
                    " in R) lies " + num(off) + " mm from where the other stations put it (limit " +
                    num(o.max_station_residual_mm) +
                    " mm): the probe was not on the burr there; touch it again");
  }
  if (fit.fre > o.max_fre_mm)
    return refuse("FRE " + num(fit.fre, 3) + " mm over " + std::to_string(n) +
                  " stations exceeds " + num(o.max_fre_mm) +
                  " mm: the touches do not agree with the arm's positions");
  if (with_bit) {
    // Per-axis station noise from the fit's own residuals (3n equations, 9 unknowns).
    const double dof = 3.0 * static_cast<double>(n) - 9.0;
    const double sigma2 = dof > 0 ? fit.fre * fit.fre * static_cast<double>(n) / dof : 0.0;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(fit.unit_covariance.block<3, 3>(6, 6) *
                                                            sigma2);
    r.bit_sd_mm = std::sqrt(std::max(0.0, es.eigenvalues().maxCoeff()));
    r.bit_correction_flange_mm = fit.delta;
    if (fit.delta.norm() > o.max_bit_correction_mm)
      return refuse("the touches put the bit's ball centre " + num(fit.delta.norm()) +
                    " mm from where the program's TCP assumed it (limit " +
                    num(o.max_bit_correction_mm) +
                    " mm): check the bit (bent, or not the one set in the planner)");
    // The transform was fitted with the bit's offset; one not trusted leaves it untrusted too.
    if (r.bit_sd_mm > o.max_bit_sd_mm)
      return refuse("the bit's offset is known only to " + num(r.bit_sd_mm, 3) +
                    " mm (1 sd, limit " + num(o.max_bit_sd_mm, 3) +
                    " mm): tilt the tour further or touch more stations");
    r.bit_calibrated = true;
  }
  r.accepted = true;
  return r;
}

}  // namespace lamina::registration
