#include "lamina/verbs/components.hpp"

#include <nlohmann/json.hpp>

#include "lamina/core/errors.hpp"
#include "lamina/core/host.hpp"
#include "lamina/verbs/common.hpp"

namespace lamina::verbs {

namespace {

const char* direction_name(core::PortDirection d) {
  return d == core::PortDirection::Output ? "out" : "in";
}

nlohmann::json port_json(const core::PortSpec& p) {
  return {{"direction", direction_name(p.direction)},
          {"topic", p.topic},
          {"type", p.type_name},
          {"profile", p.profile}};
}

int components(const ComponentsOptions& o, const core::ComponentRegistry& registry,
               std::ostream& out) {
  if (!o.ports) {
    for (const auto& n : registry.names()) out << n << "\t" << registry.description(n) << "\n";
    return 0;
  }
  if (o.json) {
    nlohmann::json doc;
    doc["host_ports"] = nlohmann::json::array({port_json(core::Host::heartbeat_port())});
    doc["components"] = nlohmann::json::array();
    for (const auto& n : registry.names()) {
      nlohmann::json c{{"type", n}, {"description", registry.description(n)}};
      c["ports"] = nlohmann::json::array();
      for (const auto& p : registry.default_ports(n)) c["ports"].push_back(port_json(p));
      c["parameters"] = registry.parameters(n);
      doc["components"].push_back(std::move(c));
    }
    out << doc.dump(2) << "\n";
    return 0;
  }
  const auto hb = core::Host::heartbeat_port();
  out << "every hosted component (written by the host):\n  out  " << hb.topic << "  "
      << hb.type_name << "  " << hb.profile << "\n";
  for (const auto& n : registry.names()) {
    out << "\n" << n << ": " << registry.description(n) << "\n";
    for (const auto& p : registry.default_ports(n)) {
      out << "  " << direction_name(p.direction)
          << (p.direction == core::PortDirection::Input ? "   " : "  ") << p.topic << "  "
          << p.type_name << "  " << p.profile << "\n";
    }
    const auto params = registry.parameters(n);
    out << "  parameters:";
    for (std::size_t i = 0; i < params.size(); ++i) out << (i ? ", " : " ") << params[i];
    if (params.empty()) out << " none";
    out << "\n";
  }
  return 0;
}

}  // namespace

int run_components(const ComponentsOptions& options, std::ostream& out, std::ostream&) {
  if (options.json && !options.ports) throw core::Error("components: --json needs --ports");
  return components(options, all_components(), out);
}

}  // namespace lamina::verbs
