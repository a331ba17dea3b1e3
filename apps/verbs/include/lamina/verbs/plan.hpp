// `lamina plan VOLUME --box BOX.json [--registration REG.json] ... --out DIR`: the whole planning
// step from files. Composes the volume loader, roi (crop, fill, median), the sampler (light grid
// and rays) and the planner (layers, virtual force, velocity, verification, URScript), then
// writes plan.json, plan.csv, program.script and two pictures into DIR.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace lamina::verbs {

// Exit code of a plan that was made and written but refused by its verification.
inline constexpr int kPlanRefused = 3;

struct PlanOptions {
  std::string volume, box, out;  // volume file or folder, box.json, output folder
  std::string registration;      // registration JSON with T_robot_image; empty: the plan is refused
  std::string tool_calibration;  // tool calibration JSON with t_tool_tip_mm (lamina register pivot)
  std::uint32_t max_points = 48;  // the surgeon's maximum point count N (Eq. 2)
  // The planner's settings as the planner component reads them (planner::read_planner_settings),
  // "NAME=VALUE" or "planner.NAME=VALUE", applied in order (a later one wins).
  std::vector<std::string> planner_settings;
  std::uint32_t box_revision = 1;  // the box edit this plan is for
  bool quiet = false;              // no progress lines on `err`
};

// 0 verified; kPlanRefused planned but refused (files written, no program, the first violation
// on `err`); bad input throws core::Error.
int run_plan(const PlanOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::verbs
