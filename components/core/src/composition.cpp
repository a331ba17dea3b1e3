#include "lamina/core/composition.hpp"

#include <fstream>
#include <set>
#include <sstream>

#include "lamina/core/errors.hpp"

namespace lamina::core {

namespace {
std::string where(const std::string& source, const YAML::Node& node) {
  const auto mark = node.Mark();
  if (mark.line < 0) return source;
  return source + ":" + std::to_string(mark.line + 1);
}

CompositionSpec parse_unchecked(const std::string& yaml_text, const std::string& source);
}  // namespace

CompositionSpec parse_composition(const std::string& yaml_text, const std::string& source) {
  // A key or value of the wrong kind (a list where a name belongs) makes yaml-cpp throw from
  // as<>(); found by fuzz_composition. It becomes a CompositionError with the line like the rest.
  try {
    return parse_unchecked(yaml_text, source);
  } catch (const YAML::Exception& e) {
    throw CompositionError(
        source + (e.mark.line >= 0 ? ":" + std::to_string(e.mark.line + 1) : std::string()) + ": " +
        e.msg + " (a key or value of the wrong kind)");
  }
}

namespace {
CompositionSpec parse_unchecked(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw CompositionError(source + ":" + std::to_string(e.mark.line + 1) +
                           ": YAML syntax error: " + e.msg);
  }
  if (!root.IsMap())
    throw CompositionError(source + ": expected a mapping with a 'components' list");
  static const std::set<std::string> known_keys = {"domain", "participant_profile", "data_sharing",
                                                   "components"};
  for (const auto& kv : root) {
    const auto key = kv.first.as<std::string>();
    if (!known_keys.count(key))
      throw CompositionError(where(source, kv.first) + ": unknown key '" + key + "'");
  }
  CompositionSpec spec;
  spec.source = source;
  try {
    if (root["domain"]) spec.domain_id = root["domain"].as<int>();
    if (root["participant_profile"])
      spec.participant_profile = root["participant_profile"].as<std::string>();
    if (root["data_sharing"]) spec.data_sharing = root["data_sharing"].as<bool>();
  } catch (const YAML::Exception& e) {
    throw CompositionError(source + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  // 7400 + 250 * domain must stay a valid UDP port (Fast DDS port arithmetic).
  if (spec.domain_id < 0 || spec.domain_id > 232) {
    throw CompositionError(source + ": domain must be in [0, 232], got " +
                           std::to_string(spec.domain_id));
  }
  const YAML::Node list = root["components"];
  if (!list || !list.IsSequence() || list.size() == 0) {
    throw CompositionError(source + ": 'components' must be a non-empty list");
  }
  std::set<std::string> names;
  for (const auto& item : list) {
    if (!item.IsMap())
      throw CompositionError(where(source, item) + ": each component must be a mapping");
    for (const auto& kv : item) {
      const auto key = kv.first.as<std::string>();
      if (key != "name" && key != "type" && key != "params") {
        throw CompositionError(where(source, kv.first) + ": unknown component key '" + key + "'");
      }
    }
    if (!item["type"]) throw CompositionError(where(source, item) + ": component without 'type'");
    ComponentSpec c;
    c.type = item["type"].as<std::string>();
    c.name = item["name"] ? item["name"].as<std::string>() : c.type;
    c.params = item["params"] ? YAML::Clone(item["params"]) : YAML::Node(YAML::NodeType::Map);
    if (!c.params.IsMap())
      throw CompositionError(where(source, item["params"]) + ": 'params' must be a mapping");
    // Parameter names are plain words; a list or mapping as a key (`? [a]: 1`) broke
    // Parameters::unread (found by fuzz_composition).
    for (const auto& kv : c.params) {
      if (!kv.first.IsScalar())
        throw CompositionError(where(source, kv.first) + ": a parameter name must be a plain word");
    }
    if (!names.insert(c.name).second) {
      throw CompositionError(where(source, item) + ": duplicate component name '" + c.name + "'");
    }
    spec.components.push_back(std::move(c));
  }
  return spec;
}
}  // namespace

CompositionSpec load_composition(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CompositionError(path + ": cannot open composition file");
  std::stringstream text;
  text << in.rdbuf();
  return parse_composition(text.str(), path);
}

void select_components(CompositionSpec& spec, const std::vector<std::string>& only) {
  if (only.empty()) return;
  std::vector<ComponentSpec> kept;
  for (const auto& name : only) {
    bool found = false;
    for (const auto& c : spec.components) {
      if (c.name == name) {
        kept.push_back(c);
        found = true;
      }
    }
    if (!found) {
      std::string known;
      for (const auto& c : spec.components) known += (known.empty() ? "" : ", ") + c.name;
      throw CompositionError(spec.source + ": --only names unknown component '" + name +
                             "' (components: " + known + ")");
    }
  }
  spec.components = std::move(kept);
}

void apply_overrides(CompositionSpec& spec, const std::vector<std::string>& overrides) {
  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    const auto dot = o.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot > eq) {
      throw CompositionError("override '" + o + "' must look like component.param=value");
    }
    const std::string component = o.substr(0, dot);
    const std::string param = o.substr(dot + 1, eq - dot - 1);
    const std::string value = o.substr(eq + 1);
    bool found = false;
    for (auto& c : spec.components) {
      if (c.name != component) continue;
      try {
        c.params[param] = YAML::Load(value);
      } catch (const YAML::Exception& e) {
        throw CompositionError("override '" + o + "': value is not valid YAML: " + e.msg);
      }
      found = true;
    }
    // Applied before --only selects the hosted ones (lamina run), so this is a typo.
    if (!found)
      throw CompositionError("override '" + o + "' names no component '" + component +
                             "' of the composition");
  }
}

}  // namespace lamina::core
