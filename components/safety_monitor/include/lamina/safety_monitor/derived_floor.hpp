// The floor the monitor derives itself, so that one fault cannot pass both the planner's
// verification and the monitor: the lamina's lower surface as the sampler found it (the pairs'
// lower points, taken into the robot frame with the registration), lifted by the plan's margin
// along up. A path whose `verified` flag says yes while a waypoint goes below this floor is
// refused. No DDS.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lamina/safety_monitor/rules.hpp"

namespace lamina::safety_monitor {

// Height of tip above the derived floor (negative: below) along up: the lower surface lifted by
// margin_mm, linear on the two triangles of each grid cell whose corners all hit the lower
// surface; over no such triangle, at the nearest lower hit within half the grid's spacing.
// nullopt where neither exists.
std::optional<double> height_above_derived_floor(const SampledSurface& surface,
                                                 const Eigen::Vector3d& up_robot, double margin_mm,
                                                 const Eigen::Vector3d& tip_robot_mm);

// Empty when every cut or transit waypoint of plan is at or above the derived floor (within
// tolerance_mm); otherwise the first that is below it, or over no sampled lower surface, with
// the numbers.
std::string path_below_derived_floor(const Plan& plan, const SampledSurface& surface,
                                     double tolerance_mm = 0.02);

}  // namespace lamina::safety_monitor
