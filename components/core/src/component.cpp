#include "lamina/core/component.hpp"

#include <chrono>

#include "lamina/core/clock.hpp"
#include "lamina/core/logging.hpp"

namespace lamina::core {

namespace detail {
std::atomic<const VirtualClock*> g_virtual_clock{nullptr};

int64_t now_realtime_ns() { return realtime_ns(); }
}  // namespace detail

Component::Component(ComponentContext context)
    : context_(std::move(context)), logger_(make_logger(context_.name)), executor_(context_.name) {
  executor_.set_error_handler([this](const std::string& what) {
    // Nothing throws out of a callback: the failure is logged and the component marked failed.
    fault("callback failed: " + what);
  });
}

Component::~Component() { stop(); }

void Component::set_state(Lifecycle to) {
  const Lifecycle from = state_.load();
  if (!transition_allowed(from, to)) {
    throw Error("component '" + name() + "': cannot go from " + to_string(from) + " to " +
                to_string(to));
  }
  state_.store(to);
}

void Component::configure() {
  set_state(Lifecycle::Configured);  // throws when not freshly constructed
  try {
    on_configure();
  } catch (...) {
    state_.store(Lifecycle::Fault);
    throw;
  }
}

void Component::start() {
  if (state_.load() != Lifecycle::Configured) {
    throw Error("component '" + name() + "': start() needs a configured component, it is " +
                to_string(state_.load()));
  }
  on_start();
  state_.store(Lifecycle::Running);
  executor_.start();
}

void Component::stop() noexcept {
  const Lifecycle from = state_.load();
  executor_.stop();
  if (from == Lifecycle::Running || from == Lifecycle::Fault) {
    try {
      on_stop();
    } catch (...) {}
  }
  state_.store(Lifecycle::Stopped);
}

void Component::fault(const std::string& reason) noexcept {
  try {
    fault_reason_ = reason;
    logger_->error("{}", reason);
  } catch (...) {}
  state_.store(Lifecycle::Fault);
}

void Component::request_shutdown(int exit_code) {
  if (context_.request_shutdown) context_.request_shutdown(exit_code);
}

PortSpec Component::make_spec(const std::string& topic, const std::string& type_name,
                              const std::string& profile, PortDirection direction,
                              const QosOverrides& overrides) {
  for (const auto& p : port_specs_) {
    if (p.topic == topic && p.direction == direction) {
      throw Error("component '" + name() + "': port on topic '" + topic + "' declared twice");
    }
  }
  PortSpec spec{topic, type_name, profile, direction, overrides};
  port_specs_.push_back(spec);
  return spec;
}

}  // namespace lamina::core
