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

  // Throws Error when the name is taken or empty.
  void add(const std::string& type_name, const std::string& description, Factory factory);
  template <class C>
  void add(const std::string& type_name, const std::string& description) {
    add(type_name, description,
        [](ComponentContext ctx) { return std::make_unique<C>(std::move(ctx)); });
  }

  bool contains(const std::string& type_name) const;
  // Throws CompositionError naming the known types when type_name is unknown.
  std::unique_ptr<Component> create(const std::string& type_name, ComponentContext context) const;
  std::vector<std::string> names() const;
  std::string description(const std::string& type_name) const;

 private:
  struct Entry {
    std::string description;
    Factory factory;
  };
  std::map<std::string, Entry> entries_;
};

}  // namespace lamina::core
