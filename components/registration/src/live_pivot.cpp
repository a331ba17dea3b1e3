#include "lamina/registration/live_pivot.hpp"

#include <cmath>
#include <limits>

#include "lamina/registration/errors.hpp"

namespace lamina::registration {

namespace {

double angle_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / M_PI;
}

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

LivePivot::LivePivot(LivePivotOptions options) : options_(options) {}

void LivePivot::add(const ToolPoseSample& pose) { poses_.push_back(pose); }

std::vector<std::size_t> LivePivot::diverse_subset() const {
  std::vector<std::size_t> chosen;
  if (poses_.empty()) return chosen;
  // Start from the pose furthest from the first one: the ends of the sweep.
  std::size_t start = 0;
  double furthest = -1;
  for (std::size_t i = 0; i < poses_.size(); ++i) {
    const double a = angle_deg(poses_[0].R_ref_tool, poses_[i].R_ref_tool);
    if (a > furthest) furthest = a, start = i;
  }
  chosen.push_back(start);
  std::vector<double> distance(poses_.size(), std::numeric_limits<double>::infinity());
  while (chosen.size() < options_.max_poses) {
    const auto& last = poses_[chosen.back()].R_ref_tool;
    std::size_t best = poses_.size();
    double best_distance = -1;
    for (std::size_t i = 0; i < poses_.size(); ++i) {
      distance[i] = std::min(distance[i], angle_deg(last, poses_[i].R_ref_tool));
      if (distance[i] > best_distance) best_distance = distance[i], best = i;
    }
    if (best == poses_.size() || best_distance < options_.pivot.min_pair_angle_deg) break;
    chosen.push_back(best);
  }
  return chosen;
}

LivePivotResult LivePivot::finish() const {
  LivePivotResult r;
  r.poses_seen = poses_.size();
  const auto subset = diverse_subset();
  r.poses_used = subset.size();
  if (subset.size() < options_.min_poses) {
    r.refusal = "only " + std::to_string(subset.size()) + " poses at least " +
                fixed(options_.pivot.min_pair_angle_deg, 0) + " degrees apart among the " +
                std::to_string(poses_.size()) + " seen (need " +
                std::to_string(options_.min_poses) +
                "): pivot the tool further, in more than one direction";
    return r;
  }
  std::vector<ToolPoseSample> chosen;
  for (std::size_t i : subset) chosen.push_back(poses_[i]);
  PivotOptions po = options_.pivot;
  po.min_poses = options_.min_poses;
  try {
    r.calibration = calibrate_pivot(chosen, PivotMethod::kLeastSquares, po);
  } catch (const RegistrationError& e) {
    r.refusal = e.what();
    return r;
  }
  if (!(r.calibration.residual_rms_mm <= options_.max_residual_rms_mm)) {
    r.refusal = "residual " + fixed(r.calibration.residual_rms_mm, 3) + " mm RMS above " +
                fixed(options_.max_residual_rms_mm, 3) +
                " mm: the tip did not stay on one point (slid in the divot, or not pivoting)";
    return r;
  }
  r.accepted = true;
  return r;
}

}  // namespace lamina::registration
