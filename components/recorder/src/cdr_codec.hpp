// A sample to and from its CDR bytes with the type's own (generated) type support: the bytes
// a DDS writer puts on the wire, encapsulation header included.
#pragma once

#include <cstdint>
#include <vector>

#include <fastdds/dds/topic/TopicDataType.hpp>

namespace lamina::recorder::detail {

inline std::vector<std::uint8_t> to_cdr(eprosima::fastdds::dds::TopicDataType& type, void* sample) {
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(sample)());
  if (!type.serialize(sample, &payload)) return {};
  return std::vector<std::uint8_t>(payload.data, payload.data + payload.length);
}

inline bool from_cdr(eprosima::fastdds::dds::TopicDataType& type, const std::vector<std::uint8_t>& cdr, void* sample) {
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(cdr.size()));
  std::copy(cdr.begin(), cdr.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(cdr.size());
  try {
    return type.deserialize(&payload, sample);
  } catch (...) {
    return false;  // fastcdr throws on truncated or malformed bytes
  }
}

}  // namespace lamina::recorder::detail
