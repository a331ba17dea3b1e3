// The demo's report (issue 11): Markdown + PNG in one folder, from the artefacts of a run:
// the plan (plan.json of `lamina plan`), the volume before and after grinding, the recorded
// RobotState stream, the Registration, the stage timings and (optionally) the C_m sweep.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lamina/core/errors.hpp"

namespace lamina::tools {

struct ReportInputs {
  std::string original, ground, box, plan_json, states_jsonl, registration_json, timings_json,
      sweep_json, status_json;
  bool phantom_truth =
      false;  // the volume is the embedded phantom: also compare with its analytic surfaces
  std::string out;
  double margin_step_mm = 0.25;
  std::vector<nlohmann::json> safety_events;  // SafetyEvent samples as JSON (a recording has them)
  std::string note;                           // a first paragraph, e.g. where the inputs came from
  bool plan_pictures = true;  // speed_force.png and layers.png (from `lamina plan`) are beside it
};

// 0 written, a JSON summary on `out`, progress on `err`; bad input throws (core::Error,
// core::InvalidArgument), any other failure too.
int write_report(const ReportInputs& in, std::ostream& out, std::ostream& err);

}  // namespace lamina::tools
