#include "lamina/core/parameters.hpp"

#include <algorithm>

namespace lamina::core {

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
  return node_[name].IsDefined() && !node_[name].IsNull();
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
