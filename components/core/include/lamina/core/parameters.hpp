// Component parameters from a composition file, with validation that names the parameter.
// Every read is recorded, so the host can reject parameters nobody asked for (a typo such as
// `rate_hx` is an error, not a silently ignored setting). A component type registers the names
// it reads (ComponentRegistry::add); reading any other name is then a bug in the component and
// throws at once, so the declared list that `lamina components --ports` prints and the READMEs
// are checked against cannot drift from the code.
#pragma once

#include <cmath>
#include <initializer_list>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "lamina/core/errors.hpp"

namespace lamina::core {

// One parameter value in code (a string, number, bool, list or YAML node), for make_params.
struct ParamValue {
  template <class T>
  ParamValue(const T& value) : node(value) {}                        // NOLINT: implicit by design
  ParamValue(const char* value) : node(std::string(value)) {}        // NOLINT
  ParamValue(const YAML::Node& value) : node(YAML::Clone(value)) {}  // NOLINT
  YAML::Node node;
};

// Component parameters built in code, typed, instead of YAML text pasted together:
//   make_params({{"topic_prefix", prefix}, {"rt_port", port}, {"tracked_tools", tools}})
// Throws ParameterError when a name is empty or given twice.
YAML::Node make_params(std::initializer_list<std::pair<std::string, ParamValue>> entries);

class Parameters {
 public:
  Parameters() : node_(YAML::NodeType::Map) {}
  // `owner` appears in every error message, e.g. "component 'sink' (probe_sink)".
  Parameters(YAML::Node node, std::string owner);

  bool has(const std::string& name) const;

  // The only names the owner may read from now on (empty: any name, for tests' own components).
  void declare(std::vector<std::string> names);
  const std::vector<std::string>& declared() const { return declared_; }

  // Required parameter; throws ParameterError when absent or not convertible.
  template <class T>
  T require(const std::string& name) const {
    note_read(name);
    if (!has(name)) fail(name, "is required but missing");
    return convert<T>(name);
  }

  template <class T>
  T get(const std::string& name, const T& fallback) const {
    note_read(name);
    if (!has(name)) return fallback;
    return convert<T>(name);
  }

  // Numeric parameter with an inclusive range check.
  double get_double(const std::string& name, double fallback, double min, double max) const;
  long long get_int(const std::string& name, long long fallback, long long min,
                    long long max) const;
  // A string from a fixed set of choices.
  std::string get_choice(const std::string& name, const std::string& fallback,
                         const std::vector<std::string>& choices) const;

  // Names present in the file but never read by the component.
  std::vector<std::string> unread() const;
  // Names the component has asked for so far.
  std::vector<std::string> read_names() const { return {read_.begin(), read_.end()}; }
  const YAML::Node& node() const { return node_; }
  const std::string& owner() const { return owner_; }

  // Sets a parameter from a "key=value" override (value parsed as YAML).
  void set_from_string(const std::string& name, const std::string& yaml_value);

  [[noreturn]] void fail(const std::string& name, const std::string& what) const;

 private:
  // Records the read; throws ParameterError when the name is not among the declared ones.
  void note_read(const std::string& name) const;
  void check_declared(const std::string& name) const;

  template <class T>
  T convert(const std::string& name) const {
    try {
      return node_[name].as<T>();
    } catch (const YAML::Exception&) {
      std::ostringstream os;
      os << "has the wrong type (value: " << YAML::Dump(node_[name]) << ")";
      fail(name, os.str());
    }
  }

  YAML::Node node_;
  std::string owner_ = "parameters";
  mutable std::set<std::string> read_;
  std::vector<std::string> declared_;
};

}  // namespace lamina::core
