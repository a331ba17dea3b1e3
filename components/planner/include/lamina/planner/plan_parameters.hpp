// The planner's settings as named parameters, read in one place: by the planner component from
// its composition parameters and by `lamina plan` from its flags and `--set planner.NAME=VALUE`,
// with one set of defaults (PlanOptions') and one set of ranges. The component adds only its
// topic names; the command only its inputs and outputs.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lamina/core/parameters.hpp"
#include "lamina/planner/plan.hpp"

namespace lamina::planner {

struct PlannerSettings {
  PlanOptions plan;
  std::string tool_id = "bit";  // the ToolCalibration the planner takes
  // The bit's ball centre in the flange frame E, mm, from `tcp_offset_mm: "x,y,z"` (the point
  // `tcp_offset_point` names: ball_centre, or ball_edge r_b beyond it on flange +z); empty:
  // wait for (or read) a tool calibration.
  std::optional<Eigen::Vector3d> tcp_offset_mm;
};

// Every name read_planner_settings reads (sorted).
const std::vector<std::string>& planner_setting_names();

// Reads every setting (the default where one is absent) and validates the whole; throws
// core::ParameterError naming the parameter and its range.
PlannerSettings read_planner_settings(const core::Parameters& params);

}  // namespace lamina::planner
