// The test's own DDS participant on a bench run's domain: it hears the plan, the planner's
// MotionProgram, the SafetyEvents and every monitor's SafetyStatus, and sends what the console
// sends (re-arm, execute) or what an attacker could (a forged MotionProgram). Plain DDS on this
// process's network: a run inside network namespaces uses `lamina operator` and `lamina echo`
// on its console's PC instead (BenchRun::start_tool).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace lamina {
class GrindingPath;
class MotionProgram;
}  // namespace lamina

namespace lamina::testing {

class BenchBus {
 public:
  BenchBus(int domain, const std::string& profile);
  ~BenchBus();
  BenchBus(const BenchBus&) = delete;
  BenchBus& operator=(const BenchBus&) = delete;

  std::optional<lamina::GrindingPath> plan() const;  // the latest
  bool wait_verified_plan(std::chrono::milliseconds timeout) const;
  // The planner's latest, as received (not one this bus forged: program_id "forged...").
  std::optional<lamina::MotionProgram> program() const;
  bool wait_program(std::chrono::milliseconds timeout) const;
  void publish_program(const lamina::MotionProgram& p);

  // OperatorCommand REARM until the primary monitor answers with an armed operator_rearm
  // SafetyEvent (every monitor hears every re-arm, but exclusive ownership shows only the
  // strongest writer's events).
  bool rearm_until_primary_armed(std::chrono::milliseconds timeout);
  // REARM until `monitor`'s own SafetyStatus says armed (the backup's events are hidden behind
  // the primary's; its status is not).
  bool rearm_until_status_armed(const std::string& monitor, std::chrono::milliseconds timeout);
  // What the monitor's own latest SafetyStatus says (false before its first).
  bool monitor_armed(const std::string& monitor) const;
  void send_execute(const std::string& plan_hash);

  // Stamps the SafetyEvents received so far with the time it is now (call right before a
  // fault: the events stamped later arrived after it).
  void stamp_events();
  // The first SafetyEvent that stopped the arm (severity STOP) stamped at or after since_ns
  // (core::monotonic_ns): rule and source.
  std::optional<std::pair<std::string, std::string>> first_stop_event_after(
      std::int64_t since_ns, std::chrono::milliseconds timeout);
  // Every SafetyEvent so far, one line each: source, rule, armed, message.
  std::vector<std::string> event_lines() const;
  std::string events_text() const;  // event_lines(), one per line

 private:
  struct Participant;
  void send_rearm();
  std::unique_ptr<Participant> p_;
};

}  // namespace lamina::testing
