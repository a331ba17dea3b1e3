// Follows a running program's progress from the measured TCP: the real-time interface carries
// no program counter, so the adapter compares the actual TCP position with the movel targets of
// the program it sent (in order, never backwards). Waypoint i counts as passed once the TCP came
// within max(r_i, tolerance) of it (a blended move turns towards the next target at r_i); the
// program is complete when the TCP rests within tolerance of the last target.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <vector>

#include "lamina/urscript/urscript.hpp"

namespace lamina::ur5::control {

class ProgressTracker {
 public:
  ProgressTracker() = default;
  ProgressTracker(std::vector<urscript::MoveL> targets, double tolerance_m, double rest_speed_m_s);

  // Returns true when the current waypoint changed.
  bool update(const Eigen::Vector3d& tcp_position_m, double tcp_speed_m_s);
  std::size_t current_waypoint() const { return current_; }  // index being approached
  std::size_t waypoint_count() const { return targets_.size(); }
  bool completed() const { return completed_; }

 private:
  std::vector<urscript::MoveL> targets_;
  double tolerance_m_ = 2e-4;
  double rest_speed_m_s_ = 1e-3;
  std::size_t current_ = 0;
  bool completed_ = false;
};

}  // namespace lamina::ur5::control
