// A sample to and from its CDR bytes with the type's own (generated) type support: the bytes
// a DDS writer puts on the wire, encapsulation header included. Glue only (Fast DDS header).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <fastdds/dds/topic/TopicDataType.hpp>

namespace lamina::recorder {

inline std::vector<std::uint8_t> to_cdr(eprosima::fastdds::dds::TopicDataType& type, void* sample) {
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(sample)());
  if (!type.serialize(sample, &payload)) return {};
  return std::vector<std::uint8_t>(payload.data, payload.data + payload.length);
}

inline bool from_cdr(eprosima::fastdds::dds::TopicDataType& type,
                     const std::vector<std::uint8_t>& cdr, void* sample) {
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(cdr.size()));
  std::copy(cdr.begin(), cdr.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(cdr.size());
  try {
    return type.deserialize(&payload, sample);
  } catch (...) {
    return false;  // fastcdr throws on truncated or malformed bytes
  }
}

// A recorded sample decoded into its generated type, e.g. decode_as<lamina::VolumeInfoPubSubType>.
template <class Support>
std::optional<typename Support::type> decode_as(const std::vector<std::uint8_t>& cdr) {
  Support support;
  typename Support::type value;
  if (!from_cdr(support, cdr, &value)) return std::nullopt;
  return value;
}

}  // namespace lamina::recorder
