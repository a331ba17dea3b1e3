#include "lamina/core/parameters.hpp"

#include <algorithm>

namespace lamina::core {

YAML::Node make_params(std::initializer_list<std::pair<std::string, ParamValue>> entries) {
  YAML::Node node(YAML::NodeType::Map);
  for (const auto& [name, value] : entries) {
    if (name.empty()) throw ParameterError("make_params: a parameter has an empty name");
    if (node[name].IsDefined()) {
      throw ParameterError("make_params: parameter '" + name + "' given twice");
    }
    node[name] = value.node;
  }
  return node;
}

Parameters::Parameters(YAML::Node node, std::string owner) : owner_(std::move(owner)) {
  if (!node || node.IsNull()) {
    node_ = YAML::Node(YAML::NodeType::Map);
  } else if (!node.IsMap()) {
    throw ParameterError(owner_ + ": params must be a mapping of name: value");
  } else {
    node_ = YAML::Clone(node);
  }
}

bool Parameters::has(const std::string& name) const {
  check_declared(name);
  return node_[name].IsDefined() && !node_[name].IsNull();
}

void Parameters::declare(std::vector<std::string> names) {
  std::sort(names.begin(), names.end());
  for (std::size_t i = 1; i < names.size(); ++i) {
    if (names[i] == names[i - 1]) {
      throw ParameterError(owner_ + ": parameter '" + names[i] + "' declared twice");
    }
  }
  declared_ = std::move(names);
}

void Parameters::note_read(const std::string& name) const {
  check_declared(name);
  read_.insert(name);
}

void Parameters::check_declared(const std::string& name) const {
  if (!declared_.empty() && !std::binary_search(declared_.begin(), declared_.end(), name)) {
    fail(name,
         "is read but its component type does not declare it (a bug: add it to the "
         "names given to ComponentRegistry::add)");
  }
}

void Parameters::fail(const std::string& name, const std::string& what) const {
  throw ParameterError(owner_ + ": parameter '" + name + "' " + what);
}

double Parameters::get_double(const std::string& name, double fallback, double min,
                              double max) const {
  const double v = get<double>(name, fallback);
  if (!std::isfinite(v) || v < min || v > max) {
    std::ostringstream os;
    os << "must be a finite number in [" << min << ", " << max << "], got " << v;
    fail(name, os.str());
  }
  return v;
}

long long Parameters::get_int(const std::string& name, long long fallback, long long min,
                              long long max) const {
  const long long v = get<long long>(name, fallback);
  if (v < min || v > max) {
    std::ostringstream os;
    os << "must be an integer in [" << min << ", " << max << "], got " << v;
    fail(name, os.str());
  }
  return v;
}

std::string Parameters::get_choice(const std::string& name, const std::string& fallback,
                                   const std::vector<std::string>& choices) const {
  const std::string v = get<std::string>(name, fallback);
  if (std::find(choices.begin(), choices.end(), v) == choices.end()) {
    std::string list;
    for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
    fail(name, "must be one of {" + list + "}, got '" + v + "'");
  }
  return v;
}

std::vector<std::string> Parameters::unread() const {
  std::vector<std::string> out;
  for (const auto& kv : node_) {
    const auto key = kv.first.IsScalar()
                         ? kv.first.Scalar()
                         : YAML::Dump(kv.first);  // compositions refuse non-scalar names
    if (!read_.count(key)) out.push_back(key);
  }
  return out;
}

void Parameters::set_from_string(const std::string& name, const std::string& yaml_value) {
  try {
    node_[name] = YAML::Load(yaml_value);
  } catch (const YAML::Exception& e) {
    fail(name, "override '" + yaml_value + "' is not valid YAML: " + e.msg);
  }
}

}  // namespace lamina::core
