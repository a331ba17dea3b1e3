// `lamina report`: the run's report (Markdown + PNG) from its artefacts (apps/tools/report), or
// from a flight recording alone.
#pragma once

#include <ostream>
#include <string>

namespace lamina::verbs {

struct ReportOptions {
  std::string recording;  // a flight recording: everything but `ground` comes from it
  // Without a recording: original, ground, box and plan are required.
  std::string original, ground, box, plan_json, states_jsonl, registration_json, timings_json,
      sweep_json, status_json;
  double margin_step_mm = 0.25;  // lateral spacing of the margin positions
  bool phantom_truth = false;    // the volume is the embedded phantom: compare with its surfaces
  std::string out;               // output folder
};

// 0 written; 2 bad input; 1 a recording that lacks what a report needs.
int run_report(const ReportOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::verbs
