// The plan on disk: plan.json (summary, options, timings, every waypoint), plan.csv (one row per
// waypoint), program.script (the URScript of a verified plan), and the registration JSON that
// `lamina plan --registration` reads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "lamina/planner/burr.hpp"
#include "lamina/planner/plan.hpp"

namespace lamina::planner {

std::string plan_to_json(const Plan& plan);
std::string plan_to_csv(const Plan& plan);

// Writes plan.json, plan.csv and (verified plans only) program.script into dir, creating it.
// Throws std::runtime_error naming the file that could not be written.
void write_plan_files(const Plan& plan, const std::string& dir);

// Registration JSON: {"T_robot_image": 4 rows of 4 numbers, "registration_id": "...",
// "valid": true, "stamp_unix_s": 1.7e9, "fre_image_tracker_mm", "fre_tracker_robot_mm",
// "predicted_tre_mm"}; only T_robot_image is required (the output of `lamina register chain`
// has it). Without stamp_unix_s the file's modification time is the registration's time;
// without "valid" it counts as valid. Throws core::InvalidArgument "<path>: <field>: <why>".
RegistrationInput load_registration_json(const std::string& path);
// The same from text; `source` names it in errors, default_stamp_ns / default_id stand in for a
// missing stamp_unix_s / registration_id.
RegistrationInput registration_from_json(const std::string& text, const std::string& source,
                                         std::int64_t default_stamp_ns,
                                         const std::string& default_id);

// What a reader of plan.json (plan_to_json) needs, read back with every field checked: the
// report measures the margin under the cut waypoints and quotes the options. Throws
// core::InvalidArgument "<source>: <field>: <why>" for anything missing, mistyped or inconsistent.
struct PlanSummary {
  std::string plan_hash;
  std::size_t waypoint_count = 0;
  std::size_t layer_count = 0;
  double margin_mm = 0, layer_thickness_mm = 0, burr_radius_mm = 0, c_m = 0, v_min_mm_s = 0,
         v_max_mm_s = 0;
  std::string velocity_mode;
  std::vector<Eigen::Vector3d> cut_tips_image_mm;  // tip G of every cut waypoint, image frame
};
PlanSummary plan_summary_from_json(const std::string& json_text, const std::string& source);
PlanSummary load_plan_summary(const std::string& path);
// Tool calibration JSON with "t_tool_tip_mm": [x, y, z] (the output of `lamina register pivot`
// has it under "least_squares" too) in the flange frame, and optionally "point": "ball_centre"
// (the default: the ball pivoted in a divot) or "ball_edge". ball_centre_in_flange_mm (burr.hpp)
// turns it into the planner's tcp_offset_mm.
struct CalibratedTcp {
  Eigen::Vector3d point_flange_mm = Eigen::Vector3d::Zero();
  CalibratedPoint point = CalibratedPoint::kBallCentre;
};
CalibratedTcp load_tcp_offset_json(const std::string& path);

}  // namespace lamina::planner
