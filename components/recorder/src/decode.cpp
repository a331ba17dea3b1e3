#include "lamina/recorder/decode.hpp"

#include <memory>

#include "lamina/recorder/cdr_codec.hpp"
#include "lamina/types/type_table.hpp"

namespace lamina::recorder {

std::optional<nlohmann::json> sample_json(const std::string& type_name,
                                          const std::vector<std::uint8_t>& cdr) {
  const auto* entry = types::find_type(type_name);
  if (!entry) return std::nullopt;
  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type(entry->make_type_support());
  std::unique_ptr<void, std::function<void(void*)>> sample(entry->new_sample(),
                                                           entry->delete_sample);
  if (!from_cdr(*type, cdr, sample.get())) return std::nullopt;
  return entry->to_json(sample.get());
}

}  // namespace lamina::recorder
