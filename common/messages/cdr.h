#pragma once
// Any navrl IDL message <-> its CDR bytes, exactly as they travel on DDS. Used by the
// experience log (rosbag2-style `data` column), by tests, and to carry weights in files.

#include <fastdds/rtps/common/SerializedPayload.h>
#include <cstdint>
#include <cstring>
#include <exception>
#include <vector>

namespace navrl::messages {

template <class PubSubType>
std::vector<std::uint8_t> to_cdr(const typename PubSubType::type& message) {
  PubSubType type;
  auto* m = const_cast<typename PubSubType::type*>(&message);
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(m)());
  if (!type.serialize(m, &payload)) return {};
  return std::vector<std::uint8_t>(payload.data, payload.data + payload.length);
}

// False when the bytes are not a valid CDR encoding of the type (truncated, garbage).
template <class PubSubType>
bool from_cdr(const std::uint8_t* data, std::size_t size, typename PubSubType::type& out) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  if (size > 0) std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  try {
    return type.deserialize(&payload, &out);
  } catch (const std::exception&) {  // fastcdr throws BadParamException on bad lengths
    return false;
  }
}

}  // namespace navrl::messages
