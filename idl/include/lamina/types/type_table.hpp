// Runtime table of every Lamina IDL struct: its type support and JSON converters.
// Lets generic tools (`lamina echo`, `lamina topics`, the recorder) handle any Lamina topic
// knowing only the type name announced in discovery. Generated from the IDL at build time.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace eprosima::fastdds::dds {
class TopicDataType;
}

namespace lamina::types {

struct TypeEntry {
  std::string type_name;  // fully scoped IDL name, e.g. "lamina::RobotState"
  std::function<eprosima::fastdds::dds::TopicDataType*()> make_type_support;
  std::function<void*()> new_sample;
  std::function<void(void*)> delete_sample;
  std::function<nlohmann::json(const void*)> to_json;
  std::function<void(const nlohmann::json&, void*)> from_json;  // throws std::invalid_argument
};

const std::vector<TypeEntry>& all_types();

// nullptr when the name is not a Lamina type.
inline const TypeEntry* find_type(const std::string& type_name) {
  for (const auto& e : all_types()) {
    if (e.type_name == type_name) return &e;
  }
  return nullptr;
}

}  // namespace lamina::types
