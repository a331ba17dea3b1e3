#include "operator_commands.hpp"

#include <chrono>
#include <condition_variable>
#include <fstream>
#include <ostream>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>

#include "imagingPubSubTypes.h"
#include "lamina/core/clock.hpp"
#include "lamina/core/bad_input.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/core/host.hpp"
#include "lamina/imaging/bounding_box.hpp"
#include "lamina/imaging_dds/box_transport.hpp"
#include "lamina/imaging_dds/geometry.hpp"
#include "planningPubSubTypes.h"
#include "registrationPubSubTypes.h"
#include "safetyPubSubTypes.h"

using namespace std::chrono_literals;

namespace lamina::tools {

namespace {

using Clock = std::chrono::steady_clock;

// One component with every port a console needs; the command functions drive it.
class Console : public core::Component {
 public:
  explicit Console(core::ComponentContext ctx) : Component(std::move(ctx)) {
    box_out = &declare_output<lamina::BoundingBoxPubSubType>("lamina/roi/box", "command");
    command_out =
        &declare_output<lamina::OperatorCommandPubSubType>("lamina/operator/command", "command");
    stop_out = &declare_output<lamina::StopCommandPubSubType>("lamina/safety/stop", "safety");
    declare_input<lamina::GrindingPathPubSubType>(
        "lamina/planner/path", "latched",
        [this](const lamina::GrindingPath& p, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m);
          path = p;
          cv.notify_all();
        });
    declare_input<lamina::MotionStatusPubSubType>(
        "lamina/robot/motion_status", "latched",
        [this](const lamina::MotionStatus& s, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m);
          status = s;
          ++status_count;
          cv.notify_all();
        });
    declare_input<lamina::SafetyStatusPubSubType>(
        "lamina/safety/status", "heartbeat",
        [this](const lamina::SafetyStatus& st, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m);
          // Stamped on arrival, on this clock: monitors on other PCs may not agree on the time.
          auto& entry = monitors[st.monitor_name().to_string()];
          entry.status = st;
          entry.received_ns = core::monotonic_ns();
          cv.notify_all();
        });
    declare_input<lamina::ToolCalibrationPubSubType>(
        "lamina/registration/tool_calibration", "latched",
        [this](const lamina::ToolCalibration& t, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m);
          calibrations.push_back(t);
          cv.notify_all();
        });
    declare_input<lamina::RegistrationPubSubType>(
        "lamina/registration/result", "latched",
        [this](const lamina::Registration& r, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m);
          registrations.push_back(r);
          if (registrations.size() > 64) registrations.erase(registrations.begin());
          cv.notify_all();
        });
    declare_input<lamina::SurfacePairsPubSubType>(
        "lamina/sampler/pairs", "latched",
        [this](const lamina::SurfacePairs& p, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m);
          sampled.emplace(p.box_id().to_string(), p.box_revision());
          cv.notify_all();
        });
    declare_input<lamina::SafetyEventPubSubType>(
        "lamina/safety/event", "safety",
        [this](const lamina::SafetyEvent& e, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m);
          events.push_back(e);
          cv.notify_all();
        });
  }
  core::Output<lamina::BoundingBox>* box_out = nullptr;
  core::Output<lamina::OperatorCommand>* command_out = nullptr;
  core::Output<lamina::StopCommand>* stop_out = nullptr;
  std::mutex m;
  std::condition_variable cv;
  std::optional<lamina::GrindingPath> path;
  std::optional<lamina::MotionStatus> status;
  std::uint64_t status_count = 0;
  std::vector<lamina::SafetyEvent> events;
  std::vector<lamina::ToolCalibration> calibrations;
  std::vector<lamina::Registration> registrations;
  // The box edits the sampler has answered (box id, revision): roi and sampler both had them.
  std::optional<std::pair<std::string, std::uint32_t>> sampled;
  struct MonitorSeen {
    lamina::SafetyStatus status;
    std::int64_t received_ns = 0;  // core::monotonic_ns()
  };
  std::map<std::string, MonitorSeen> monitors;  // by monitor name, latest status
};

struct Session {
  core::ComponentRegistry registry;
  std::unique_ptr<core::Host> host;
  Console* console = nullptr;
  explicit Session(const OperatorOptions& o) {
    registry.add<Console>("console", "operator commands from a terminal");
    core::HostOptions ho;
    ho.domain_id = o.domain;
    ho.participant_name = "lamina_operator";
    ho.participant_profile = o.profile;
    ho.security = core::security_from_environment("console");
    host = std::make_unique<core::Host>(ho);
    console = &dynamic_cast<Console&>(
        host->add(registry, {o.operator_id, "console", YAML::Node(YAML::NodeType::Map)}));
    host->configure_all();
    host->start_all();
  }
  ~Session() { host->stop_all(); }
};

template <class T>
bool wait_matched(core::Output<T>& out, int readers, double timeout_s) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (out.matched_readers() < readers) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(10ms);
  }
  // Discovery is one-sided for a moment: the reader may not know this writer yet. Readers
  // beyond the ones asked for (a recorder, a second console) are still matching: wait until
  // the count has not changed for 1 s (at most 3 s more; 250 ms lost a recorder's match on a
  // loaded VM).
  int count = out.matched_readers();
  auto stable_since = Clock::now();
  const auto settle_deadline = Clock::now() + 3s;
  while (Clock::now() - stable_since < 1s && Clock::now() < settle_deadline) {
    std::this_thread::sleep_for(10ms);
    if (out.matched_readers() != count) {
      count = out.matched_readers();
      stable_since = Clock::now();
    }
  }
  return true;
}

std::string command_id(const std::string& what) {
  return what + "-" + std::to_string(core::realtime_ns());
}

// A new command of this console's, once somebody reads lamina/operator/command: stamped now,
// named `what`-<stamp>, this operator's. Empty, said on `err`, when nobody reads it in time.
std::optional<lamina::OperatorCommand> new_command(Console& c, const OperatorOptions& o,
                                                   const std::string& what,
                                                   lamina::OperatorAction action,
                                                   std::ostream& err) {
  if (!wait_matched(*c.command_out, 1, o.timeout_s)) {
    err << "error: nobody reads lamina/operator/command within " << o.timeout_s << " s\n";
    return std::nullopt;
  }
  lamina::OperatorCommand cmd;
  cmd.header().stamp_ns(core::realtime_ns());
  cmd.command_id(command_id(what));
  cmd.action(action);
  cmd.operator_id(o.operator_id);
  return cmd;
}

const char* state_name(lamina::MotionState s) {
  switch (s) {
    case lamina::MOTION_IDLE:
      return "idle";
    case lamina::MOTION_RUNNING:
      return "running";
    case lamina::MOTION_COMPLETED:
      return "completed";
    case lamina::MOTION_STOPPED:
      return "stopped";
    case lamina::MOTION_FAULT:
      return "fault";
  }
  return "?";
}

nlohmann::json vector_json(const lamina::Vector3& v) {
  const Eigen::Vector3d e = imaging::vector_from_idl(v);
  if (!e.allFinite()) return nullptr;
  return {e.x(), e.y(), e.z()};
}

nlohmann::json calibration_json(const lamina::ToolCalibration& c) {
  nlohmann::json j = {{"tool_id", c.tool_id().to_string()},
                      {"command_id", c.command_id().to_string()},
                      {"accepted", c.accepted()},
                      {"reference_frame", c.reference_frame().to_string()},
                      {"method", c.method().to_string()},
                      {"point", c.point().to_string()},
                      {"t_tool_tip_mm", vector_json(c.t_tool_tip_mm())},
                      {"predicted_sd_mm", c.predicted_sd_mm()},
                      {"pivot_point_mm", vector_json(c.pivot_point_mm())},
                      {"residual_rms_mm", c.residual_rms_mm()},
                      {"condition_number", c.condition_number()},
                      {"pose_count", c.pose_count()},
                      {"poses_seen", c.poses_seen()},
                      {"max_jaccard", c.max_jaccard()},
                      {"min_pair_angle_deg", c.min_pair_angle_deg()},
                      {"converged", c.converged()}};
  if (!c.accepted()) j["refusal"] = c.refusal().to_string();
  return j;
}

}  // namespace

int operator_calibrate(const OperatorOptions& o, const std::string& tool_id, double duration_s,
                       std::ostream& out, std::ostream& err) {
  if (tool_id.empty() || tool_id.size() > 63)
    throw core::Error("operator calibrate: the tool id must be 1 to 63 characters");
  if (!(duration_s >= 1.0 && duration_s <= 600.0))
    throw core::Error("operator calibrate: --duration must be in [1, 600] s (got " +
                      std::to_string(duration_s) + ")");
  Session s(o);
  auto& c = *s.console;
  auto made = new_command(c, o, "calibrate-" + tool_id, lamina::OPERATOR_CALIBRATE_TOOL, err);
  if (!made) return 1;
  lamina::OperatorCommand& cmd = *made;
  cmd.tool_id(tool_id);
  cmd.duration_s(duration_s);
  const std::string id = cmd.command_id().to_string();
  c.command_out->publish(cmd);
  if (!o.quiet)
    err << "operator: pivot " << tool_id << " in its divot for " << duration_s
        << " s (lean it 20-30 degrees and turn it round)\n";
  // The registration component answers once per command id; until it has, the same command
  // again (it starts a command id once): the writer may have matched another reader first.
  const auto start = Clock::now();
  const auto deadline = start + std::chrono::duration<double>(duration_s + o.timeout_s);
  auto last_sent = start;
  auto last_print = start;
  std::unique_lock<std::mutex> lock(c.m);
  std::optional<lamina::ToolCalibration> answer;
  while (!answer) {
    c.cv.wait_for(lock, 200ms);
    for (const auto& cal : c.calibrations)
      if (cal.command_id().to_string() == id) answer = cal;
    if (answer) break;
    const auto now = Clock::now();
    if (now > deadline) {
      err << "error: no calibration of " << tool_id << " within " << duration_s + o.timeout_s
          << " s (is the registration component running?)\n";
      return 1;
    }
    if (now - start < 2s && now - last_sent > 500ms) {
      c.command_out->publish(cmd);
      last_sent = now;
    }
    if (!o.quiet && now - last_print > 2s) {
      const double elapsed = std::chrono::duration<double>(now - start).count();
      err << "operator: collecting " << tool_id << " poses, " << std::min(elapsed, duration_s)
          << " of " << duration_s << " s\n";
      last_print = now;
    }
  }
  out << calibration_json(*answer).dump(1) << "\n";
  if (!answer->accepted()) {
    err << "operator: calibration of " << tool_id << " refused: " << answer->refusal() << "\n";
    return 1;
  }
  if (!o.quiet)
    err << "operator: " << tool_id << " calibrated, residual " << answer->residual_rms_mm()
        << " mm RMS over " << answer->pose_count() << " of " << answer->poses_seen() << " poses\n";
  return 0;
}

int operator_send_box(const OperatorOptions& o, const std::string& path, unsigned revision,
                      std::ostream& err) {
  const imaging::BoundingBox box =
      core::as_bad_input("", [&] { return imaging::load_box_json(path); });
  Session s(o);
  // roi and sampler both read the box.
  if (!wait_matched(*s.console->box_out, 2, o.timeout_s)) {
    err << "error: no roi and sampler on domain " << o.domain << " within " << o.timeout_s << " s ("
        << s.console->box_out->matched_readers() << " box readers)\n";
    return 1;
  }
  auto sample = imaging::box_to_idl(box, revision);
  // Answered when the sampler's surface for this edit arrives (it needs the roi's filtered
  // volume of the same edit, so both had the box). The box is a command on a volatile topic: a
  // reader that matched after the write never gets it (with roi, sampler and registration
  // reading, two matched readers need not include the roi), so until the answer, the same edit
  // again each second; roi and sampler run an edit once (same box id and revision).
  const std::pair<std::string, std::uint32_t> edit{box.box_id, revision};
  auto& c = *s.console;
  std::unique_lock<std::mutex> lock(c.m);
  const auto deadline = Clock::now() + std::chrono::duration<double>(o.timeout_s);
  int sent = 0;
  while (c.sampled != edit) {
    if (Clock::now() > deadline) {
      err << "error: box '" << box.box_id << "' revision " << revision
          << ": no sampled surface from roi and sampler within " << o.timeout_s << " s (sent "
          << sent << " time(s); is the volume loaded, is the box over bone? see their logs)\n";
      return 1;
    }
    lock.unlock();
    c.box_out->publish(sample);
    ++sent;
    if (!o.quiet && sent == 1)
      err << "operator: box '" << box.box_id << "' revision " << revision << " sent\n";
    lock.lock();
    c.cv.wait_for(lock, 1s, [&] { return c.sampled == edit; });
  }
  if (!o.quiet)
    err << "operator: box '" << box.box_id << "' revision " << revision << " sampled (sent " << sent
        << " time(s))\n";
  return 0;
}

namespace {

int execute_in_session(Session& s, const OperatorOptions& o, const std::string& hash,
                       std::size_t waypoints, std::ostream& err, const std::string& status_out,
                       bool follow) {
  auto& c = *s.console;
  std::unique_lock<std::mutex> lock(c.m, std::defer_lock);
  if (!wait_matched(*c.command_out, 1, o.timeout_s)) {
    err << "error: no ur5_adapter reads lamina/operator/command\n";
    return 1;
  }
  lamina::OperatorCommand cmd;
  cmd.header().stamp_ns(core::realtime_ns());
  cmd.command_id(command_id("execute"));
  cmd.action(lamina::OPERATOR_EXECUTE);
  cmd.plan_hash(hash);
  cmd.operator_id(o.operator_id);
  c.command_out->publish(cmd);
  if (!o.quiet) err << "operator: EXECUTE " << hash << " (" << waypoints << " waypoints)\n";
  if (!follow) return 0;
  lock.lock();
  std::string last_line;
  int rc = 1;
  auto last_print = Clock::now() - 10s;
  auto last_sent = Clock::now();
  const auto answer_deadline = Clock::now() + std::chrono::duration<double>(o.timeout_s);
  for (;;) {
    c.cv.wait_for(lock, 200ms);
    // The command writer matched one reader, not necessarily the adapter's (the monitors read
    // it too, and with DDS Security each pair matches after its own handshake): until the
    // adapter answers, the same command again. It runs a command id once, so this is safe.
    const bool answered = c.status && c.status->plan_hash().to_string() == hash &&
                          c.status->state() != lamina::MOTION_IDLE;
    if (!answered && Clock::now() > answer_deadline) {
      err << "error: the ur5_adapter did not answer EXECUTE " << hash << " within " << o.timeout_s
          << " s\n";
      return 1;
    }
    if (!answered && Clock::now() - last_sent > 500ms) {
      c.command_out->publish(cmd);
      last_sent = Clock::now();
    }
    if (c.status && c.status->plan_hash().to_string() == hash) {
      const auto st = c.status->state();
      if (!o.quiet && (Clock::now() - last_print > 1s || st != lamina::MOTION_RUNNING)) {
        err << "operator: " << state_name(st) << " waypoint " << c.status->current_waypoint() << "/"
            << c.status->waypoint_count()
            << (c.status->message().to_string().empty()
                    ? ""
                    : " (" + c.status->message().to_string() + ")")
            << "\n";
        last_print = Clock::now();
      }
      if (st == lamina::MOTION_COMPLETED) rc = 0;
      if (st == lamina::MOTION_COMPLETED || st == lamina::MOTION_STOPPED ||
          st == lamina::MOTION_FAULT)
        break;
    }
    for (const auto& e : c.events) {
      if (e.severity() == lamina::SAFETY_STOP && !o.quiet)
        err << "operator: safety stop [" << e.rule() << "] " << e.message() << "\n";
    }
    c.events.clear();
  }
  if (!status_out.empty()) {
    nlohmann::json j = {{"plan_hash", hash},
                        {"state", state_name(c.status->state())},
                        {"current_waypoint", c.status->current_waypoint()},
                        {"waypoint_count", c.status->waypoint_count()},
                        {"message", c.status->message().to_string()}};
    std::ofstream(status_out) << j.dump(1) << "\n";
  }
  return rc;
}

// The planner's answer to `cmd` (already published once): its path of `purpose` newer than the
// command. The command goes again every 0.5 s until then (each component starts a command id
// once; one sent while discovery is still one-sided is lost). `answered_otherwise`, checked under
// the lock at every wake-up, ends the wait early when true (it has printed why). Empty then, or
// after the timeout (said on `err`, with `hint`).
std::optional<lamina::GrindingPath> wait_for_path(Session& s, const OperatorOptions& o,
                                                  lamina::OperatorCommand& cmd,
                                                  lamina::PathPurpose purpose,
                                                  const std::string& what, const std::string& hint,
                                                  std::ostream& err,
                                                  const std::function<bool()>& answered_otherwise) {
  auto& c = *s.console;
  std::unique_lock<std::mutex> lock(c.m);
  const auto deadline = Clock::now() + std::chrono::duration<double>(o.timeout_s);
  auto last_sent = Clock::now();
  const auto sent_ns = static_cast<std::int64_t>(cmd.header().stamp_ns());
  while (!(c.path && c.path->purpose() == purpose &&
           static_cast<std::int64_t>(c.path->header().stamp_ns()) >= sent_ns)) {
    if (answered_otherwise && answered_otherwise()) return std::nullopt;
    if (Clock::now() > deadline) {
      err << "error: no " << what << " from the planner within " << o.timeout_s << " s (" << hint
          << ")\n";
      return std::nullopt;
    }
    if (Clock::now() - last_sent > 500ms) {
      c.command_out->publish(cmd);
      last_sent = Clock::now();
    }
    c.cv.wait_for(lock, 200ms);
  }
  return *c.path;
}

// The surgeon's re-arm before a program of the planner's (`o.rearm_before_tour` monitors; none
// when 0), then EXECUTE followed to its end. 0 when it completed.
int rearm_and_run(Session& s, const OperatorOptions& o, const lamina::GrindingPath& path,
                  const std::string& what, std::ostream& err) {
  if (o.rearm_before_tour > 0) {
    OperatorOptions r = o;
    r.monitors = o.rearm_before_tour;
    r.quiet = true;
    if (operator_rearm(r, err, err) != 0) {
      err << "operator: the safety monitors did not arm for the " << what << "\n";
      return 1;
    }
  }
  return execute_in_session(s, o, path.plan_hash().to_string(), path.waypoints().size(), err, "",
                            true);
}

}  // namespace

int operator_execute(const OperatorOptions& o, const std::string& plan_hash, std::ostream& err,
                     const std::string& status_out, bool follow) {
  Session s(o);
  auto& c = *s.console;
  std::unique_lock<std::mutex> lock(c.m);
  const auto deadline = Clock::now() + std::chrono::duration<double>(o.timeout_s);
  const bool got = c.cv.wait_until(lock, deadline, [&] {
    return c.path && c.path->verified() &&
           (plan_hash.empty() || c.path->plan_hash().to_string() == plan_hash);
  });
  if (!got) {
    err << "error: no verified plan" << (plan_hash.empty() ? "" : " " + plan_hash) << " within "
        << o.timeout_s << " s"
        << (c.path ? " (the latest plan is " +
                         std::string(c.path->verified() ? "verified" : "refused") + ")"
                   : "")
        << "\n";
    return 1;
  }
  const std::string hash = c.path->plan_hash().to_string();
  const std::size_t waypoints = c.path->waypoints().size();
  lock.unlock();
  return execute_in_session(s, o, hash, waypoints, err, status_out, follow);
}

nlohmann::json registration_json(const lamina::Registration& r) {
  auto matrix = [](const lamina::Transform4& t) {
    nlohmann::json rows = nlohmann::json::array();
    for (int i = 0; i < 4; ++i)
      rows.push_back({t.m()[4 * i], t.m()[4 * i + 1], t.m()[4 * i + 2], t.m()[4 * i + 3]});
    return rows;
  };
  nlohmann::json residuals = nlohmann::json::array();
  for (double v : r.tracker_robot_residuals_mm()) residuals.push_back(v);
  nlohmann::json j = {{"registration_id", r.registration_id().to_string()},
                      {"command_id", r.command_id().to_string()},
                      {"valid", r.valid()},
                      {"tracker_robot_method", r.tracker_robot_method().to_string()},
                      {"T_robot_tracker", matrix(r.T_robot_tracker())},
                      {"T_tracker_image", matrix(r.T_tracker_image())},
                      {"T_robot_image", matrix(r.T_robot_image())},
                      {"fre_image_tracker_mm", r.fre_image_tracker_mm()},
                      {"fre_tracker_robot_mm", r.fre_tracker_robot_mm()},
                      {"tracker_robot_residuals_mm", residuals},
                      {"tre_image_tracker_mm", r.tre_image_tracker_mm()},
                      {"tre_tracker_robot_mm", r.tre_tracker_robot_mm()},
                      {"predicted_tre_mm", r.predicted_tre_mm()},
                      {"probe_calibration_residual_mm", r.probe_calibration_residual_mm()},
                      {"target_image_mm", vector_json(r.target_image_mm())},
                      {"offset_correction_mm", r.offset_correction_mm()},
                      {"offset_direction_robot", vector_json(r.offset_direction_robot())},
                      {"inputs", r.inputs().to_string()}};
  if (!r.valid()) j["refusal"] = r.refusal().to_string();
  return j;
}

int operator_correct_offset(const OperatorOptions& o, std::ostream& out, std::ostream& err) {
  Session s(o);
  auto& c = *s.console;
  auto made = new_command(c, o, "correct-offset", lamina::OPERATOR_CORRECT_OFFSET, err);
  if (!made) return 1;
  lamina::OperatorCommand& cmd = *made;
  const std::string id = cmd.command_id().to_string();
  const std::int64_t sent_ns = cmd.header().stamp_ns();
  c.command_out->publish(cmd);
  // 1. The planner's approach.
  const auto approach =
      wait_for_path(s, o, cmd, lamina::PATH_CONTACT_APPROACH, "approach",
                    "is there a verified plan? the planner's log says why", err, {});
  if (!approach) return 1;
  const std::string hash = approach->plan_hash().to_string();
  if (!o.quiet)
    err << "operator: approach " << hash << ": down the plan's start until the force shows "
        << "contact\n";
  // 2. The guarded move: the adapter reports it completed once the arm is back at its entry.
  if (rearm_and_run(s, o, *approach, "approach", err) != 0) {
    err << "operator: the approach did not complete; no offset correction\n";
    return 1;
  }
  // 3. The registration answers with the corrected chain, or withdraws it; then the planner
  // plans again under it (a new hash).
  std::unique_lock<std::mutex> lock(c.m);
  const auto deadline = Clock::now() + std::chrono::duration<double>(o.timeout_s);
  std::optional<lamina::Registration> answer;
  for (;;) {
    for (const auto& r : c.registrations)
      if (r.command_id().to_string() == id && r.header().stamp_ns() >= sent_ns) answer = r;
    if (answer && !answer->valid()) {
      out << registration_json(*answer).dump() << "\n";
      err << "operator: offset correction refused: " << answer->refusal() << "\n";
      return 1;
    }
    if (answer && c.path && c.path->purpose() == lamina::PATH_GRINDING &&
        c.path->registration_id().to_string() == answer->registration_id().to_string())
      break;
    if (Clock::now() > deadline) {
      err << "error: "
          << (answer ? "no plan under the corrected registration"
                     : "no Registration answering " + id)
          << " within " << o.timeout_s << " s\n";
      return 1;
    }
    c.cv.wait_for(lock, 200ms);
  }
  auto j = registration_json(*answer);
  j["approach_hash"] = hash;
  j["plan_hash"] = c.path->plan_hash().to_string();
  j["plan_verified"] = c.path->verified();
  out << j.dump() << "\n";  // one line: JSON lines, as echo
  if (!c.path->verified()) {
    err << "operator: the plan under the corrected registration was refused (the planner's log "
           "says why)\n";
    return 1;
  }
  if (!o.quiet)
    err << "operator: offset corrected by " << answer->offset_correction_mm()
        << " mm along N_d; plan " << c.path->plan_hash().to_string() << "\n";
  return 0;
}

int operator_register_robot(const OperatorOptions& o, double duration_s, std::ostream& out,
                            std::ostream& err) {
  if (!(duration_s >= 5.0 && duration_s <= 600.0))
    throw core::Error("operator register-robot: --duration must be in [5, 600] s (got " +
                      std::to_string(duration_s) + ")");
  Session s(o);
  auto& c = *s.console;
  auto made = new_command(c, o, "register-robot", lamina::OPERATOR_REGISTER_ROBOT, err);
  if (!made) return 1;
  lamina::OperatorCommand& cmd = *made;
  cmd.duration_s(duration_s);
  const std::string id = cmd.command_id().to_string();
  c.command_out->publish(cmd);
  // 1. The planner answers with the tour; a refusal before any tour (no probe calibration): the
  // registration says so at once.
  const auto tour = wait_for_path(
      s, o, cmd, lamina::PATH_ROBOT_REGISTRATION, "robot registration tour",
      "does the planner know the bit (its calibration or bit_drawing_ball_centre_mm)? its log "
      "says why",
      err, [&] {
        for (const auto& r : c.registrations)
          if (r.command_id().to_string() == id && !r.valid()) {
            out << registration_json(r).dump() << "\n";  // one line: JSON lines, as echo
            err << "operator: robot registration refused: " << r.refusal() << "\n";
            return true;
          }
        return false;
      });
  if (!tour) return 1;
  const std::string hash = tour->plan_hash().to_string();
  if (!o.quiet)
    err << "operator: tour " << hash << ": " << tour->waypoints().size()
        << " stations; touch the burr with the probe at each stop\n";
  // 2. The surgeon re-arms the monitors for the tour when asked to (they accept it without a
  // registration: it is checked in frame R alone); it runs like any program.
  if (rearm_and_run(s, o, *tour, "tour", err) != 0) {
    err << "operator: the tour did not complete; no robot registration\n";
    return 1;
  }
  // 3. The registration component solves when the tour's program has ended.
  std::unique_lock<std::mutex> lock(c.m);
  const auto deadline = Clock::now() + std::chrono::duration<double>(o.timeout_s);
  for (;;) {
    for (const auto& answer : c.registrations)
      if (answer.command_id().to_string() == id) {
        const lamina::Registration r = answer;  // a copy: the wait below lets the list grow
        // The bit's calibration from the same touches (tilted stations) is published just
        // before the Registration answering the command; it rides along in the one line.
        auto j = registration_json(r);
        c.cv.wait_for(lock, 1s, [&] {
          for (const auto& cal : c.calibrations)
            if (cal.command_id().to_string() == id) return true;
          return false;
        });
        for (const auto& cal : c.calibrations)
          if (cal.command_id().to_string() == id) j["bit_calibration"] = calibration_json(cal);
        out << j.dump() << "\n";  // one line: JSON lines, as echo
        if (!r.valid()) {
          err << "operator: robot registration refused: " << r.refusal() << "\n";
          return 1;
        }
        if (!o.quiet)
          err << "operator: tracker -> robot registered, FRE " << r.fre_tracker_robot_mm()
              << " mm over " << r.tracker_robot_residuals_mm().size() << " stations; chain TRE "
              << r.predicted_tre_mm() << " mm at the target\n";
        return 0;
      }
    if (Clock::now() > deadline) {
      err << "error: no Registration answering " << id << " within " << o.timeout_s << " s\n";
      return 1;
    }
    c.cv.wait_for(lock, 200ms);
  }
}

int operator_speed(const OperatorOptions& o, double fraction, std::ostream& err) {
  if (!(fraction >= 0.0 && fraction <= 1.0))
    throw core::InvalidArgument("speed override must be 0-100 %, got " +
                                std::to_string(100.0 * fraction) + " %");
  Session s(o);
  auto& c = *s.console;
  if (!wait_matched(*c.command_out, 1, o.timeout_s)) {
    err << "error: nobody reads lamina/operator/command\n";
    return 1;
  }
  std::uint64_t seen = 0;
  {
    std::lock_guard<std::mutex> lock(c.m);
    seen = c.status_count;
  }
  lamina::OperatorCommand cmd;
  cmd.action(lamina::OPERATOR_SET_SPEED_SLIDER);
  cmd.speed_fraction(fraction);
  cmd.header().stamp_ns(core::realtime_ns());
  cmd.command_id(command_id("speed"));
  cmd.operator_id(o.operator_id);
  c.command_out->publish(cmd);
  std::unique_lock<std::mutex> lock(c.m);
  std::string answer;
  const bool answered = c.cv.wait_for(lock, std::chrono::duration<double>(o.timeout_s), [&] {
    if (c.status_count == seen || !c.status) return false;
    answer = c.status->message().to_string();
    return answer.rfind("speed override", 0) == 0;
  });
  if (!answered) {
    err << "error: the ur5_adapter did not answer the speed override within " << o.timeout_s
        << " s\n";
    return 1;
  }
  if (answer.find("refused") != std::string::npos) {
    err << "refused: " << answer << "\n";
    return 1;
  }
  if (!o.quiet) err << answer << "\n";
  return 0;
}

int operator_simple(const OperatorOptions& o, const std::string& action, std::ostream& err) {
  Session s(o);
  auto& c = *s.console;
  if (action == "stop") {
    if (!wait_matched(*c.stop_out, 1, o.timeout_s)) {
      err << "error: nobody reads lamina/safety/stop\n";
      return 1;
    }
    lamina::StopCommand stop;
    stop.channel("operator");
    stop.header().stamp_ns(core::realtime_ns());
    stop.command_id(command_id("stop"));
    stop.kind(lamina::STOP_MOTION);
    stop.rule("operator");
    stop.reason("operator stop from the terminal");
    c.stop_out->publish(stop);
    return 0;
  }
  lamina::OperatorCommand cmd;
  if (action == "power-on")
    cmd.action(lamina::OPERATOR_POWER_ON);
  else if (action == "power-off")
    cmd.action(lamina::OPERATOR_POWER_OFF);
  else if (action == "unlock")
    cmd.action(lamina::OPERATOR_UNLOCK_PROTECTIVE_STOP);
  else
    throw core::Error("unknown operator action '" + action + "'");
  if (!wait_matched(*c.command_out, 1, o.timeout_s)) {
    err << "error: nobody reads lamina/operator/command\n";
    return 1;
  }
  cmd.header().stamp_ns(core::realtime_ns());
  cmd.command_id(command_id(action));
  cmd.operator_id(o.operator_id);
  c.command_out->publish(cmd);
  return 0;
}

int operator_rearm(const OperatorOptions& o, std::ostream& out, std::ostream& err) {
  Session s(o);
  auto& c = *s.console;
  if (!wait_matched(*c.command_out, o.monitors, o.timeout_s)) {
    err << "error: " << c.command_out->matched_readers()
        << " reader(s) of lamina/operator/command within " << o.timeout_s << " s, " << o.monitors
        << " safety monitor(s) expected\n";
    return 1;
  }
  const auto deadline = Clock::now() + std::chrono::duration<double>(o.timeout_s);
  std::int64_t sent_ns = 0;
  int sends = 0;
  std::map<std::string, Console::MonitorSeen> seen;
  // Armed means: a status received after our first re-arm says so (an older "armed" may have
  // been latched off since).
  auto armed_after_send = [&](const Console::MonitorSeen& m) {
    return m.status.armed() && m.received_ns >= sent_ns;
  };
  while (true) {
    lamina::OperatorCommand cmd;
    cmd.action(lamina::OPERATOR_REARM);
    cmd.header().stamp_ns(core::realtime_ns());
    cmd.command_id(command_id("rearm"));
    cmd.operator_id(o.operator_id);
    if (sends == 0) sent_ns = core::monotonic_ns();
    c.command_out->publish(cmd);
    ++sends;
    std::unique_lock<std::mutex> lock(c.m);
    c.cv.wait_for(lock, 500ms, [&] {
      int armed = 0;
      for (const auto& [name, st] : c.monitors) armed += armed_after_send(st) ? 1 : 0;
      return armed >= o.monitors && armed == static_cast<int>(c.monitors.size());
    });
    seen = c.monitors;
    lock.unlock();
    int armed = 0;
    for (const auto& [name, st] : seen) armed += armed_after_send(st) ? 1 : 0;
    if (armed >= o.monitors && armed == static_cast<int>(seen.size())) break;
    if (Clock::now() > deadline) {
      err << "error: " << armed << " of "
          << std::max<int>(o.monitors, static_cast<int>(seen.size()))
          << " safety monitor(s) armed after " << sends << " re-arm(s) in " << o.timeout_s
          << " s\n";
      for (const auto& [name, m] : seen) {
        if (!armed_after_send(m))
          err << "  " << name << ": NOT ARMED"
              << (m.status.reason().to_string().empty() ? "" : ": " + m.status.reason().to_string())
              << "\n";
      }
      if (static_cast<int>(seen.size()) < o.monitors)
        err << "  " << o.monitors - static_cast<int>(seen.size())
            << " monitor(s) never reported on lamina/safety/status\n";
      return 1;
    }
  }
  if (!o.quiet) {
    for (const auto& [name, m] : seen)
      out << name << ": ARMED (channel " << m.status.channel().to_string() << ", strength "
          << m.status.ownership_strength()
          << (m.status.active_plan_hash().to_string().empty()
                  ? std::string(", no plan")
                  : ", plan " + m.status.active_plan_hash().to_string())
          << ")\n";
  }
  return 0;
}

}  // namespace lamina::tools
