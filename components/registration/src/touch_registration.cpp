#include "lamina/registration/touch_registration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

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
  if (min_probe_frames < 1) throw core::InvalidArgument("min_probe_frames must be at least 1");
  if (probe_window_s >= min_dwell_s)
    throw core::InvalidArgument("probe_window_s must be shorter than min_dwell_s");
}

Eigen::Vector3d ball_centre_from_tcp_mm(const Eigen::Vector3d& tcp_position_mm,
                                        const Eigen::Vector3d& tcp_rotvec_rad,
                                        double burr_radius_mm) {
  const double angle = tcp_rotvec_rad.norm();
  const Eigen::Matrix3d R =
      angle < 1e-12 ? Eigen::Matrix3d::Identity()
                    : Eigen::AngleAxisd(angle, tcp_rotvec_rad / angle).toRotationMatrix();
  return tcp_position_mm - burr_radius_mm * R.col(2);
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
  for (const auto& s : r.stations) {
    robot_pts.push_back(s.robot_mm);
    tracker_pts.push_back(s.tracker_mm);
  }
  PairedRegistration fit;
  try {
    fit = register_paired_points(tracker_pts, robot_pts, {}, "touched points (tracker)",
                                 "burr stations (robot)");
  } catch (const std::exception& e) {
    return refuse(std::string("the stations cannot fix a transform: ") + e.what());
  }
  r.T_robot_tracker = fit.T_target_source;
  r.residuals_mm = fit.residuals_mm;
  r.fre_mm = fit.fre_mm;
  // The worst station against the fit of the others: a touch off the burr stands out there
  // (in the fit of all, it pulls the others towards itself and hides half its error).
  std::size_t worst = 0;
  for (std::size_t k = 1; k < n; ++k)
    if (fit.residuals_mm[k] > fit.residuals_mm[worst]) worst = k;
  if (n > 3) {
    Points rs, ts;
    for (std::size_t k = 0; k < n; ++k)
      if (k != worst) {
        rs.push_back(robot_pts[k]);
        ts.push_back(tracker_pts[k]);
      }
    const auto others = fit_rigid_unchecked(ts, rs);
    const double off = (others * tracker_pts[worst] - robot_pts[worst]).norm();
    if (off > o.max_station_residual_mm)
      return refuse("station " + std::to_string(worst + 1) + " (burr at " + mm3(robot_pts[worst]) +
                    " in R) lies " + num(off) + " mm from where the other stations put it (limit " +
                    num(o.max_station_residual_mm) +
                    " mm): the probe was not on the burr there; touch it again");
  }
  if (fit.fre_mm > o.max_fre_mm)
    return refuse("FRE " + num(fit.fre_mm, 3) + " mm over " + std::to_string(n) +
                  " stations exceeds " + num(o.max_fre_mm) +
                  " mm: the touches do not agree with the arm's positions");
  r.accepted = true;
  return r;
}

}  // namespace lamina::registration
