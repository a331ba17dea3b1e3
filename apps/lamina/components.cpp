// `lamina components`: the component types this executable can host; with --ports, each
// type's ports (topic, type, profile, direction) and parameters as the code declares them, so
// docs/TOPICS.md and the component READMEs can be checked against the code (tests/docs).
#include <iostream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "lamina/core/host.hpp"

namespace lamina::app {

namespace {

struct ComponentsOptions {
  bool ports = false;
  bool json = false;
};

const char* direction_name(core::PortDirection d) {
  return d == core::PortDirection::Output ? "out" : "in";
}

nlohmann::json port_json(const core::PortSpec& p) {
  return {{"direction", direction_name(p.direction)},
          {"topic", p.topic},
          {"type", p.type_name},
          {"profile", p.profile}};
}

int run_components(const ComponentsOptions& o, const core::ComponentRegistry& registry,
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

void add_components_command(CLI::App& app, Action& action,
                            const core::ComponentRegistry& registry) {
  auto o = std::make_shared<ComponentsOptions>();
  auto* cmd = app.add_subcommand("components", "List the component types this executable can host");
  cmd->add_flag("--ports", o->ports,
                "each type's ports (direction, topic, type, QoS profile; every parameter at its "
                "default) and parameters, from the code");
  cmd->add_flag("--json", o->json, "with --ports: one JSON document");
  cmd->callback([&action, o, &registry] {
    action = [o, &registry] {
      if (o->json && !o->ports) {
        std::cerr << "error: components: --json needs --ports\n";
        return 2;
      }
      return run_components(*o, registry, std::cout);
    };
  });
}

}  // namespace lamina::app
