// `lamina report`: the CLI binding of verbs::run_report.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "lamina/verbs/report.hpp"

namespace lamina::app {

void add_report_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<verbs::ReportOptions>();
  auto* cmd = app.add_subcommand("report",
                                 "Write the run report: timings, registration, achieved margin, "
                                 "force, safety events (Markdown + PNG)");
  cmd->add_option(
      "recording", o->recording,
      "a flight recording (lamina record / lamina run --record): everything else comes from it");
  cmd->add_option("--original", o->original, "the volume before grinding");
  cmd->add_option("--ground", o->ground,
                  "the volume after grinding (lamina sim ur5 --save-volume, or a scan)");
  cmd->add_option("--box", o->box, "the bounding box");
  cmd->add_option("--plan", o->plan_json, "plan.json of the executed plan (lamina plan)");
  cmd->add_option("--states", o->states_jsonl,
                  "RobotState recorded as JSON lines (lamina echo lamina/robot/state)");
  cmd->add_option("--registration", o->registration_json,
                  "the Registration as JSON (lamina echo lamina/registration/result)");
  cmd->add_option("--timings", o->timings_json, "stage timings JSON {stage: ms}");
  cmd->add_option("--sweep", o->sweep_json, "constant vs C_m sweep (lamina bench grinding-sweep)");
  cmd->add_option("--status", o->status_json,
                  "the final MotionStatus (lamina operator execute --status-out)");
  cmd->add_option("--margin-step", o->margin_step_mm,
                  "lateral spacing of the margin positions, mm");
  cmd->add_flag("--phantom", o->phantom_truth,
                "the volume is the embedded phantom: also compare with its analytic surfaces");
  cmd->add_option("--out", o->out, "output folder")->required();
  cmd->callback(
      [&action, o] { action = [o] { return verbs::run_report(*o, std::cout, std::cerr); }; });
}

}  // namespace lamina::app
