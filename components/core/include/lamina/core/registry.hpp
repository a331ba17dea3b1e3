// Component types by name, so a composition file can say `type: planner`. Registration is
// explicit (each component library exposes a register function) because static-initialiser
// tricks are silently dropped by the linker from static libraries.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "lamina/core/component.hpp"

namespace lamina::core {

class ComponentRegistry {
 public:
  using Factory = std::function<std::unique_ptr<Component>(ComponentContext)>;

  // Throws Error when the name is taken or empty. `parameters`: every name the type reads;
  // instances made by create() may read no other (empty: no check, for tests' own helpers).
  void add(const std::string& type_name, const std::string& description, Factory factory,
           std::vector<std::string> parameters = {});
  template <class C>
  void add(const std::string& type_name, const std::string& description,
           std::vector<std::string> parameters = {}) {
    add(
        type_name, description,
        [](ComponentContext ctx) { return std::make_unique<C>(std::move(ctx)); },
        std::move(parameters));
  }

  bool contains(const std::string& type_name) const;
  // Throws CompositionError naming the known types when type_name is unknown.
  std::unique_ptr<Component> create(const std::string& type_name, ComponentContext context) const;
  std::vector<std::string> names() const;
  std::string description(const std::string& type_name) const;
  // The parameter names the type declared, sorted.
  std::vector<std::string> parameters(const std::string& type_name) const;
  // The ports an instance declares with every parameter at its default: made with no
  // transport, so nothing is bound and nothing is sent.
  std::vector<PortSpec> default_ports(const std::string& type_name) const;

 private:
  struct Entry {
    std::string description;
    Factory factory;
    std::vector<std::string> parameters;
  };
  std::map<std::string, Entry> entries_;
};

}  // namespace lamina::core
