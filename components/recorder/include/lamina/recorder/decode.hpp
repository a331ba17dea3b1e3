// A recorded sample's bytes as JSON, through the generated type table (for summaries,
// comparisons and reports; replay itself never decodes to JSON).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace lamina::recorder {

// nullopt: unknown type or bytes that do not decode as it.
std::optional<nlohmann::json> sample_json(const std::string& type_name,
                                          const std::vector<std::uint8_t>& cdr);

}  // namespace lamina::recorder
