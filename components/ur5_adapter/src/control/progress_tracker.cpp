#include "lamina/ur5/control/progress_tracker.hpp"

#include <algorithm>

namespace lamina::ur5::control {

ProgressTracker::ProgressTracker(std::vector<urscript::MoveL> targets, double tolerance_m,
                                 double rest_speed_m_s)
    : targets_(std::move(targets)), tolerance_m_(tolerance_m), rest_speed_m_s_(rest_speed_m_s) {}

bool ProgressTracker::update(const Eigen::Vector3d& p, double speed) {
  if (targets_.empty() || completed_) return false;
  const std::size_t before = current_;
  while (current_ + 1 < targets_.size()) {
    const auto& t = targets_[current_];
    const double reach = std::max(t.r_m, tolerance_m_) + 1e-9;
    if ((p - t.target.position_m).norm() > reach) break;
    ++current_;
  }
  if (current_ + 1 == targets_.size() &&
      (p - targets_.back().target.position_m).norm() <= tolerance_m_ && speed <= rest_speed_m_s_) {
    completed_ = true;
  }
  return current_ != before;
}

}  // namespace lamina::ur5::control
