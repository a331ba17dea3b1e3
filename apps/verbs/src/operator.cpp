#include "lamina/verbs/operator.hpp"

#include "lamina/core/errors.hpp"
#include "lamina/verbs/common.hpp"
#include "operator_commands.hpp"

namespace lamina::verbs {

int run_operator(const OperatorOptions& options, std::ostream& out, std::ostream& err) {
  tools::OperatorOptions o;
  o.domain = resolve_domain(options.domain);
  o.profile = options.profile;
  o.timeout_s = options.timeout_s;
  o.operator_id = options.operator_id;
  o.quiet = options.quiet;
  o.monitors = options.monitors;
  o.rearm_before_tour = options.rearm_before_tour;
  const std::string& c = options.command;
  if (c == "box") return tools::operator_send_box(o, options.box, options.revision, err);
  if (c == "execute")
    return tools::operator_execute(o, options.plan_hash, err, options.status_out, options.follow);
  if (c == "rearm") return tools::operator_rearm(o, out, err);
  if (c == "calibrate")
    return tools::operator_calibrate(o, options.tool_id, options.duration_s, out, err);
  if (c == "register-robot")
    return tools::operator_register_robot(o, options.registration_duration_s, out, err);
  if (c == "correct-offset") return tools::operator_correct_offset(o, out, err);
  if (c == "speed") return tools::operator_speed(o, options.speed_percent / 100.0, err);
  if (c == "power-on" || c == "power-off" || c == "unlock" || c == "stop")
    return tools::operator_simple(o, c, err);
  throw core::Error("operator: unknown command '" + c +
                    "' (box, execute, rearm, calibrate, register-robot, correct-offset, speed, "
                    "power-on, "
                    "power-off, unlock, stop)");
}

}  // namespace lamina::verbs
