#include "lamina/registration/live_pivot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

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

double predicted_tip_sd_mm(const std::vector<ToolPoseSample>& poses, double residual_rms_mm) {
  // The least-squares pivot solves A [t; c] = -p with A's rows [R_i, -I]; with independent
  // per-coordinate noise sigma the solution's covariance is sigma^2 (A^T A)^-1. sigma comes
  // from the fit's own 3-D residual RMS, per coordinate and corrected for the 6 unknowns.
  const auto n = static_cast<double>(poses.size());
  if (poses.size() < 3) return std::numeric_limits<double>::infinity();
  Eigen::Matrix<double, 6, 6> AtA = Eigen::Matrix<double, 6, 6>::Zero();
  for (const auto& s : poses) {
    Eigen::Matrix<double, 3, 6> a;
    a << s.R_ref_tool, -Eigen::Matrix3d::Identity();
    AtA += a.transpose() * a;
  }
  const Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(AtA);
  if (!lu.isInvertible()) return std::numeric_limits<double>::infinity();
  const Eigen::Matrix3d cov_t = lu.inverse().topLeftCorner<3, 3>();
  const double sigma = residual_rms_mm / std::sqrt(3.0) * std::sqrt(3.0 * n / (3.0 * n - 6.0));
  const double largest =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov_t).eigenvalues().maxCoeff();
  return sigma * std::sqrt(std::max(0.0, largest));
}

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
  // Spaced by angle alone, two poses tilted the same way by 20 and 25 degrees are 5 degrees
  // apart yet alike by Eq. 3 (J ~ 0.95): drop the later-chosen pose of the most alike pair
  // until the subset passes the check it will be held to, or is down to min_poses (then the
  // calibration refuses with the pair named).
  while (chosen.size() > options_.min_poses) {
    std::vector<ToolPoseSample> candidate;
    for (std::size_t i : chosen) candidate.push_back(poses_[i]);
    PoseDiversity d;
    try {
      d = assess_pose_diversity(candidate, options_.pivot);
    } catch (const RegistrationError&) {
      break;  // calibrate_pivot in finish() says what is wrong with these poses
    }
    if (!(d.max_jaccard > options_.pivot.max_jaccard)) break;
    chosen.erase(chosen.begin() + static_cast<std::ptrdiff_t>(d.jaccard_pair[1]));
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
  r.tip_sd_mm = predicted_tip_sd_mm(chosen, r.calibration.residual_rms_mm);
  if (!(r.tip_sd_mm <= options_.max_tip_sd_mm)) {
    r.refusal = "the tip is known only to " + fixed(r.tip_sd_mm, 2) + " mm (1 sd, limit " +
                fixed(options_.max_tip_sd_mm, 2) +
                " mm): the tool leaned too little; pivot the tool further, in more than one "
                "direction";
    return r;
  }
  r.accepted = true;
  return r;
}

}  // namespace lamina::registration
