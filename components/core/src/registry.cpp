#include "lamina/core/registry.hpp"

#include "lamina/core/errors.hpp"

namespace lamina::core {

void ComponentRegistry::add(const std::string& type_name, const std::string& description,
                            Factory factory, std::vector<std::string> parameters) {
  if (type_name.empty()) throw Error("component type name must not be empty");
  if (!factory) throw Error("component type '" + type_name + "' has no factory");
  if (entries_.count(type_name)) throw Error("component type '" + type_name + "' registered twice");
  Parameters check;  // refuses a name declared twice
  check.declare(parameters);
  entries_.emplace(type_name, Entry{description, std::move(factory), check.declared()});
}

bool ComponentRegistry::contains(const std::string& type_name) const {
  return entries_.count(type_name) > 0;
}

std::unique_ptr<Component> ComponentRegistry::create(const std::string& type_name,
                                                     ComponentContext context) const {
  const auto it = entries_.find(type_name);
  if (it == entries_.end()) {
    std::string known;
    for (const auto& kv : entries_) known += (known.empty() ? "" : ", ") + kv.first;
    throw CompositionError("unknown component type '" + type_name + "' (known: " + known + ")");
  }
  if (!it->second.parameters.empty()) context.params.declare(it->second.parameters);
  return it->second.factory(std::move(context));
}

std::vector<std::string> ComponentRegistry::names() const {
  std::vector<std::string> out;
  for (const auto& kv : entries_) out.push_back(kv.first);
  return out;
}

std::string ComponentRegistry::description(const std::string& type_name) const {
  const auto it = entries_.find(type_name);
  return it == entries_.end() ? std::string() : it->second.description;
}

}  // namespace lamina::core

namespace lamina::core {

std::vector<std::string> ComponentRegistry::parameters(const std::string& type_name) const {
  const auto it = entries_.find(type_name);
  return it == entries_.end() ? std::vector<std::string>() : it->second.parameters;
}

std::vector<PortSpec> ComponentRegistry::default_ports(const std::string& type_name) const {
  ComponentContext context;
  context.name = type_name;
  context.type = type_name;
  context.params =
      Parameters(YAML::Node(YAML::NodeType::Map), "component type '" + type_name + "'");
  return create(type_name, std::move(context))->ports();
}

}  // namespace lamina::core
