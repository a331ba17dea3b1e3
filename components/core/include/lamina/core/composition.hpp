// Composition files (apps/compositions/*.yaml): which components a process hosts, with their
// parameters, on which domain and with which transport profile. The same file runs as one
// process or, with --only, as one process per component.
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace lamina::core {

struct ComponentSpec {
  std::string name;
  std::string type;
  YAML::Node params;
};

struct CompositionSpec {
  std::string source;  // file name, for messages
  int domain_id = 0;
  std::string participant_profile = "loopback";
  bool data_sharing = true;  // false forces every byte through the transports
  std::vector<ComponentSpec> components;
};

// Throws CompositionError with the file and line on any problem.
CompositionSpec load_composition(const std::string& path);
CompositionSpec parse_composition(const std::string& yaml_text, const std::string& source);

// Keeps only the named components; unknown names are a CompositionError.
void select_components(CompositionSpec& spec, const std::vector<std::string>& only);
// Applies "component.param=value" overrides; unknown component is a CompositionError.
void apply_overrides(CompositionSpec& spec, const std::vector<std::string>& overrides);

}  // namespace lamina::core
