// `lamina operator box|execute|rearm|power-on|power-off|unlock|stop`: the console's commands
// from a terminal (apps/tools/operator).
#include "commands.hpp"
#include "operator_commands.hpp"

namespace lamina::app {

void add_operator_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<tools::OperatorOptions>();
  auto* cmd = app.add_subcommand(
      "operator", "Send what the surgeon's console sends: box, execute, rearm, power, stop");
  cmd->require_subcommand(1);
  auto common = [o](CLI::App* c) {
    c->add_option("--domain", o->domain, "DDS domain (default: $LAMINA_DOMAIN, else 0)");
    c->add_option("--timeout", o->timeout_s, "seconds to wait for the system");
    c->add_option("--profile", o->profile, "participant profile (loopback, lan)");
    c->add_option("--operator-id", o->operator_id, "who sends it (logged)");
    c->add_flag("--quiet", o->quiet, "no progress lines");
  };
  auto box_path = std::make_shared<std::string>();
  auto revision = std::make_shared<unsigned>(1);
  auto* box = cmd->add_subcommand("box", "send a bounding box to roi and sampler");
  box->add_option("box", *box_path, "box JSON (docs/BOX_FORMAT.md)")->required();
  box->add_option("--revision", *revision, "box revision (increase with every edit)");
  common(box);
  box->callback([&action, o, box_path, revision] {
    action = [o, box_path, revision] {
      o->domain = resolve_domain(o->domain);
      return tools::operator_send_box(*o, *box_path, *revision);
    };
  });
  auto hash = std::make_shared<std::string>();
  auto status_out = std::make_shared<std::string>();
  auto no_follow = std::make_shared<bool>(false);
  auto* exec = cmd->add_subcommand("execute", "run the verified plan on the robot and follow it");
  exec->add_option("--plan-hash", *hash, "the plan to run (default: the latest verified plan)");
  exec->add_option("--status-out", *status_out, "write the final MotionStatus here (JSON)");
  exec->add_flag("--no-follow", *no_follow, "send EXECUTE and return");
  common(exec);
  exec->callback([&action, o, hash, status_out, no_follow] {
    action = [o, hash, status_out, no_follow] {
      o->domain = resolve_domain(o->domain);
      return tools::operator_execute(*o, *hash, *status_out, !*no_follow);
    };
  });
  auto* rearm = cmd->add_subcommand(
      "rearm", "re-arm the safety monitors and wait until every one says armed");
  rearm
      ->add_option("--monitors", o->monitors,
                   "how many safety monitors must answer armed (the bench runs 2)")
      ->check(CLI::Range(1, 16));
  common(rearm);
  rearm->callback([&action, o] {
    action = [o] {
      o->domain = resolve_domain(o->domain);
      return tools::operator_rearm(*o);
    };
  });
  for (const char* name : {"power-on", "power-off", "unlock", "stop"}) {
    auto* sub = cmd->add_subcommand(name, std::string("send ") + name);
    common(sub);
    const std::string what = name;
    sub->callback([&action, o, what] {
      action = [o, what] {
        o->domain = resolve_domain(o->domain);
        return tools::operator_simple(*o, what);
      };
    });
  }
}

}  // namespace lamina::app
