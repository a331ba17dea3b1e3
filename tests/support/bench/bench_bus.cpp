#include "bench_bus.hpp"

#include <mutex>
#include <thread>

#include "lamina/core/clock.hpp"
#include "lamina/core/host.hpp"
#include "planningPubSubTypes.h"
#include "poll.hpp"
#include "safetyPubSubTypes.h"
#include "test_components.hpp"

using namespace std::chrono_literals;

namespace lamina::testing {

namespace {

// What the console writes: the operator's commands, and a program (to forge one).
class ConsoleOutputs : public core::Component {
 public:
  explicit ConsoleOutputs(core::ComponentContext ctx) : Component(std::move(ctx)) {
    program = &declare_output<lamina::MotionProgramPubSubType>("lamina/robot/program", "command");
    command =
        &declare_output<lamina::OperatorCommandPubSubType>("lamina/operator/command", "command");
  }
  core::Output<lamina::MotionProgram>* program = nullptr;
  core::Output<lamina::OperatorCommand>* command = nullptr;
};

template <class Support>
Collector<Support>* add_collector(core::Host& host, const core::ComponentRegistry& registry,
                                  const std::string& name, const std::string& type,
                                  const std::string& topic, const std::string& profile) {
  return dynamic_cast<Collector<Support>*>(&host.add(
      registry, core::ComponentSpec{name, type,
                                    core::make_params({{"topic", topic}, {"profile", profile}})}));
}

}  // namespace

struct BenchBus::Participant {
  core::ComponentRegistry registry;
  std::unique_ptr<core::Host> host;
  ConsoleOutputs* console = nullptr;
  Collector<lamina::SafetyEventPubSubType>* events = nullptr;
  Collector<lamina::GrindingPathPubSubType>* paths = nullptr;
  Collector<lamina::MotionProgramPubSubType>* programs = nullptr;
  Collector<lamina::SafetyStatusPubSubType>* statuses = nullptr;
  std::vector<std::int64_t> event_received_ns;  // parallel to events->samples (filled lazily)
  int seq = 0;

  Participant(int domain, const std::string& profile) {
    registry.add<ConsoleOutputs>("console", "");
    registry.add<Collector<lamina::SafetyEventPubSubType>>("event_collector", "");
    registry.add<Collector<lamina::GrindingPathPubSubType>>("path_collector", "");
    registry.add<Collector<lamina::MotionProgramPubSubType>>("program_collector", "");
    registry.add<Collector<lamina::SafetyStatusPubSubType>>("status_collector", "");
    core::HostOptions ho;
    ho.domain_id = domain;
    ho.participant_profile = profile;
    ho.participant_name = "bench_bus";
    ho.heartbeats = false;
    host = std::make_unique<core::Host>(ho);
    console = dynamic_cast<ConsoleOutputs*>(&host->add(
        registry, core::ComponentSpec{"console", "console", YAML::Node(YAML::NodeType::Map)}));
    events = add_collector<lamina::SafetyEventPubSubType>(
        *host, registry, "events", "event_collector", "lamina/safety/event", "safety");
    paths = add_collector<lamina::GrindingPathPubSubType>(
        *host, registry, "paths", "path_collector", "lamina/planner/path", "latched");
    programs = add_collector<lamina::MotionProgramPubSubType>(
        *host, registry, "programs", "program_collector", "lamina/robot/program", "command");
    statuses = add_collector<lamina::SafetyStatusPubSubType>(
        *host, registry, "statuses", "status_collector", "lamina/safety/status", "heartbeat");
    host->configure_all();
    host->start_all();
  }
  ~Participant() { host->stop_all(); }

  void send(lamina::OperatorAction action, const std::string& plan_hash = "") {
    lamina::OperatorCommand c;
    c.command_id((action == lamina::OPERATOR_REARM ? "rearm-" : "execute-") +
                 std::to_string(++seq));
    c.action(action);
    if (!plan_hash.empty()) c.plan_hash(plan_hash);
    c.operator_id("bench-bus");
    console->command->publish(c);
  }
};

BenchBus::BenchBus(int domain, const std::string& profile)
    : p_(std::make_unique<Participant>(domain, profile)) {}

BenchBus::~BenchBus() = default;

std::optional<lamina::GrindingPath> BenchBus::plan() const {
  std::lock_guard<std::mutex> lock(p_->paths->mutex());
  if (p_->paths->samples.empty()) return std::nullopt;
  return p_->paths->samples.back();
}

bool BenchBus::wait_verified_plan(std::chrono::milliseconds timeout) const {
  return p_->paths->wait_until(
      [&] { return !p_->paths->samples.empty() && p_->paths->samples.back().verified(); }, timeout);
}

std::optional<lamina::MotionProgram> BenchBus::program() const {
  std::lock_guard<std::mutex> lock(p_->programs->mutex());
  const auto& all = p_->programs->samples;
  for (auto it = all.rbegin(); it != all.rend(); ++it) {
    if (it->program_id().to_string().rfind("forged", 0) != 0) return *it;
  }
  return std::nullopt;
}

bool BenchBus::wait_program(std::chrono::milliseconds timeout) const {
  return p_->programs->wait_until([&] { return !p_->programs->samples.empty(); }, timeout);
}

void BenchBus::publish_program(const lamina::MotionProgram& p) {
  lamina::MotionProgram copy = p;
  p_->console->program->publish(copy);
}

bool BenchBus::rearm_until_primary_armed(std::chrono::milliseconds timeout) {
  auto& events = *p_->events;
  return poll_until(
      [&] {
        std::size_t before = 0;
        {
          std::lock_guard<std::mutex> lock(events.mutex());
          before = events.samples.size();
        }
        p_->send(lamina::OPERATOR_REARM);
        return events.wait_until(
            [&] {
              for (std::size_t i = before; i < events.samples.size(); ++i) {
                const auto& e = events.samples[i];
                if (e.rule().to_string() == "operator_rearm" && e.armed()) return true;
              }
              return false;
            },
            500ms);
      },
      timeout);
}

bool BenchBus::rearm_until_status_armed(const std::string& monitor,
                                        std::chrono::milliseconds timeout) {
  return poll_until(
      [&] {
        if (monitor_armed(monitor)) return true;
        p_->send(lamina::OPERATOR_REARM);
        std::this_thread::sleep_for(300ms);
        return monitor_armed(monitor);
      },
      timeout);
}

bool BenchBus::monitor_armed(const std::string& monitor) const {
  std::lock_guard<std::mutex> lock(p_->statuses->mutex());
  const auto& all = p_->statuses->samples;
  for (auto it = all.rbegin(); it != all.rend(); ++it) {
    if (it->monitor_name().to_string() == monitor) return it->armed();
  }
  return false;
}

void BenchBus::send_execute(const std::string& plan_hash) {
  p_->send(lamina::OPERATOR_EXECUTE, plan_hash);
}

// Receive times of the events, stamped when first looked at after arrival (polled every 5 ms
// by first_stop_event_after).
void BenchBus::stamp_events() {
  std::lock_guard<std::mutex> lock(p_->events->mutex());
  while (p_->event_received_ns.size() < p_->events->samples.size())
    p_->event_received_ns.push_back(core::monotonic_ns());
}

std::optional<std::pair<std::string, std::string>> BenchBus::first_stop_event_after(
    std::int64_t since_ns, std::chrono::milliseconds timeout) {
  std::optional<std::pair<std::string, std::string>> r;
  poll_until(
      [&] {
        stamp_events();
        std::lock_guard<std::mutex> lock(p_->events->mutex());
        const auto& all = p_->events->samples;
        for (std::size_t i = 0; i < all.size() && i < p_->event_received_ns.size(); ++i) {
          if (p_->event_received_ns[i] < since_ns || all[i].severity() != lamina::SAFETY_STOP)
            continue;
          r = std::make_pair(all[i].rule().to_string(), all[i].header().source().to_string());
          return true;
        }
        return false;
      },
      timeout);
  return r;
}

std::vector<std::string> BenchBus::event_lines() const {
  std::lock_guard<std::mutex> lock(p_->events->mutex());
  std::vector<std::string> out;
  for (const auto& e : p_->events->samples) {
    out.push_back(e.header().source().to_string() + " " + e.rule().to_string() +
                  (e.armed() ? " armed: " : " not armed: ") + e.message().to_string());
  }
  return out;
}

std::string BenchBus::events_text() const {
  std::string s;
  for (const auto& l : event_lines()) s += l + "\n";
  return s;
}

}  // namespace lamina::testing
