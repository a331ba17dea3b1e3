#include "lamina/verbs/topics.hpp"

#include <chrono>
#include <cstdio>
#include <thread>

#include <nlohmann/json.hpp>

#include "discovery.hpp"
#include "lamina/core/host.hpp"
#include "lamina/verbs/common.hpp"

namespace lamina::verbs {

namespace {}  // namespace

int run_topics(const TopicsOptions& o, std::ostream& out, std::ostream& err) {
  DiscoveryListener listener;
  core::Host host(tool_options(o.domain, o.profile, &listener, "lamina:topics"));
  std::this_thread::sleep_for(
      std::chrono::duration<double>(o.wait_s));  // discovery time is the point
  const auto all = listener.snapshot();
  if (o.json) {
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& [name, t] : all) {
      rows.push_back({{"topic", name},
                      {"type", t.type_name},
                      {"writers", t.writers.size()},
                      {"readers", t.readers.size()},
                      {"reliable", t.reliability == fdds::RELIABLE_RELIABILITY_QOS},
                      {"durability", durability_name(t.durability)}});
    }
    out << rows.dump(2) << "\n";
    return 0;
  }
  char line[160];
  std::snprintf(line, sizeof line, "%-40s %-28s %7s %7s\n", "TOPIC", "TYPE", "WRITERS", "READERS");
  out << line;
  for (const auto& [name, t] : all) {
    std::snprintf(line, sizeof line, "%-40s %-28s %7zu %7zu\n", name.c_str(), t.type_name.c_str(),
                  t.writers.size(), t.readers.size());
    out << line;
  }
  if (all.empty())
    err << "no topics seen on domain " << resolve_domain(o.domain) << " within " << o.wait_s
        << " s\n";
  return 0;
}

}  // namespace lamina::verbs
