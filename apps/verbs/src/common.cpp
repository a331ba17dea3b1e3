#include "lamina/verbs/common.hpp"

#include <pthread.h>

#include <cstdlib>

#include "lamina/console/console_component.hpp"
#include "lamina/ndi_adapter/ndi_component.hpp"
#include "lamina/planner/planner_component.hpp"
#include "lamina/registration/registration_component.hpp"
#include "lamina/roi/roi_component.hpp"
#include "lamina/safety_monitor/safety_monitor_component.hpp"
#include "lamina/sampler/sampler_component.hpp"
#include "lamina/ur5/ur5_adapter_component.hpp"
#include "lamina/volume/volume_component.hpp"
#include "probe.hpp"
#include "volume_sink.hpp"

namespace lamina::verbs {

void register_all_components(core::ComponentRegistry& registry) {
  probe::register_components(registry);
  volume::register_components(registry);
  roi::register_components(registry);
  tools::register_volume_sink(registry);
  sampler::register_components(registry);
  registration::register_components(registry);
  planner::register_components(registry);
  ur5::register_components(registry);
  ndi::register_components(registry);
  safety_monitor::register_components(registry);
  console::register_components(registry);
}

const core::ComponentRegistry& all_components() {
  static const core::ComponentRegistry registry = [] {
    core::ComponentRegistry r;
    register_all_components(r);
    return r;
  }();
  return registry;
}

sigset_t block_stop_signals() {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  return signals;
}

int resolve_domain(int cli_value) {
  if (cli_value >= 0) return cli_value;
  if (const char* env = std::getenv("LAMINA_DOMAIN"); env && *env) return std::atoi(env);
  return 0;
}

}  // namespace lamina::verbs
