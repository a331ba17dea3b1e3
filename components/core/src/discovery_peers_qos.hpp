// Unicast discovery peers (discovery_peers.hpp) in a participant's QoS. Internal to
// lamina_core_dds.
#pragma once

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <string>
#include <vector>

namespace lamina::core {

// Replaces the profile's initial peers with `peers` (UDPv4, the well-known discovery ports of
// every participant id the transport's maxInitialPeersRange covers) and gives the participant
// an explicit metatraffic unicast locator on every interface of the profile, which makes Fast
// DDS drop its multicast discovery locators. Nothing changes for an empty list.
void apply_discovery_peers(eprosima::fastdds::dds::DomainParticipantQos& qos,
                           const std::vector<std::string>& peers);

}  // namespace lamina::core
