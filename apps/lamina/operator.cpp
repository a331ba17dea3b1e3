// `lamina operator
// box|execute|rearm|calibrate|register-robot|correct-offset|speed|power-on|power-off|unlock|stop`:
// the CLI binding of verbs::run_operator.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "lamina/verbs/operator.hpp"

namespace lamina::app {

void add_operator_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<verbs::OperatorOptions>();
  auto* cmd = app.add_subcommand(
      "operator",
      "Send what the surgeon's console sends: box, execute, rearm, calibrate, register-robot, "
      "correct-offset, speed, power, stop");
  cmd->require_subcommand(1);
  // Every subcommand's options, and the action that runs it as the verb's `command`.
  auto add = [&action, o, cmd](const std::string& name, const std::string& help) {
    auto* c = cmd->add_subcommand(name, help);
    c->add_option("--domain", o->domain, "DDS domain (default: $LAMINA_DOMAIN, else 0)");
    c->add_option("--timeout", o->timeout_s, "seconds to wait for the system");
    c->add_option("--profile", o->profile, "participant profile (loopback, lan)");
    c->add_option("--operator-id", o->operator_id, "who sends it (logged)");
    c->add_flag("--quiet", o->quiet, "no progress lines");
    c->callback([&action, o, name] {
      o->command = name;
      action = [o] { return verbs::run_operator(*o, std::cout, std::cerr); };
    });
    return c;
  };
  auto* box = add("box", "send a bounding box to roi and sampler");
  box->add_option("box", o->box, "box JSON (docs/BOX_FORMAT.md)")->required();
  box->add_option("--revision", o->revision, "box revision (increase with every edit)");
  auto* exec = add("execute", "run the verified plan on the robot and follow it");
  exec->add_option("--plan-hash", o->plan_hash,
                   "the plan to run (default: the latest verified plan)");
  exec->add_option("--status-out", o->status_out, "write the final MotionStatus here (JSON)");
  exec->add_flag_function(
      "--no-follow", [o](std::int64_t n) { o->follow = n == 0; }, "send EXECUTE and return");
  auto* rearm = add("rearm", "re-arm the safety monitors and wait until every one says armed");
  rearm
      ->add_option("--monitors", o->monitors,
                   "how many safety monitors must answer armed (the bench runs 2)")
      ->check(CLI::Range(1, 16));
  auto* calibrate = add("calibrate", "pivot-calibrate a tracked tool live and print the result");
  calibrate->add_option("tool", o->tool_id, "the tool pivoted (e.g. M_P)")->required();
  calibrate->add_option("--duration", o->duration_s, "seconds of pivoting (default 15)")
      ->check(CLI::Range(1.0, 600.0));
  auto* reg = add("register-robot",
                  "register the tracker to the robot live: the planner's tour runs, the probe "
                  "touches the burr at each stop; print the Registration");
  reg->add_option("--duration", o->registration_duration_s,
                  "most seconds to collect touches (default 120; it solves when the tour ends)")
      ->check(CLI::Range(5.0, 600.0));
  reg->add_option("--rearm", o->rearm_before_tour,
                  "re-arm this many safety monitors once the tour is planned (the surgeon's "
                  "re-arm before running it)")
      ->check(CLI::Range(0, 16));
  auto* offset = add("correct-offset",
                     "offset correction by contact: the planner's approach runs down the plan's "
                     "start until the force shows contact; print the corrected Registration and "
                     "the new plan");
  offset
      ->add_option("--rearm", o->rearm_before_tour,
                   "re-arm this many safety monitors once the approach is planned")
      ->check(CLI::Range(0, 16));
  auto* speed = add("speed", "set the speed override (the controller's speed slider, RTDE)");
  speed->add_option("percent", o->speed_percent, "0-100 % of the planned speeds")
      ->required()
      ->check(CLI::Range(0.0, 100.0));
  for (const char* name : {"power-on", "power-off", "unlock", "stop"})
    add(name, std::string("send ") + name);
}

}  // namespace lamina::app
