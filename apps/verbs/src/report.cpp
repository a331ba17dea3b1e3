#include "lamina/verbs/report.hpp"

#include <utility>

#include "from_recording.hpp"
#include "lamina/core/errors.hpp"
#include "report.hpp"

namespace lamina::verbs {

int run_report(const ReportOptions& o, std::ostream& out, std::ostream& err) {
  if (!o.recording.empty()) {
    tools::RecordingReportOptions ro;
    ro.recording = o.recording;
    ro.out = o.out;
    ro.ground = o.ground;
    ro.phantom_truth = o.phantom_truth;
    ro.margin_step_mm = o.margin_step_mm;
    return tools::write_report_from_recording(ro, out, err);
  }
  for (const auto& [name, value] :
       {std::pair<const char*, const std::string*>{"--original", &o.original},
        {"--ground", &o.ground},
        {"--box", &o.box},
        {"--plan", &o.plan_json}}) {
    if (value->empty()) throw core::Error(std::string(name) + " is required (or give a recording)");
  }
  tools::ReportInputs in;
  in.original = o.original;
  in.ground = o.ground;
  in.box = o.box;
  in.plan_json = o.plan_json;
  in.states_jsonl = o.states_jsonl;
  in.registration_json = o.registration_json;
  in.timings_json = o.timings_json;
  in.sweep_json = o.sweep_json;
  in.status_json = o.status_json;
  in.phantom_truth = o.phantom_truth;
  in.out = o.out;
  in.margin_step_mm = o.margin_step_mm;
  return tools::write_report(in, out, err);
}

}  // namespace lamina::verbs
