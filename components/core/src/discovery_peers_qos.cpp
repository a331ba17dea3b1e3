#include "discovery_peers_qos.hpp"

#include <fastdds/rtps/common/Locator.h>
#include <fastrtps/utils/IPLocator.h>

namespace lamina::core {

void apply_discovery_peers(eprosima::fastdds::dds::DomainParticipantQos& qos,
                           const std::vector<std::string>& peers) {
  if (peers.empty()) return;
  using eprosima::fastrtps::rtps::IPLocator;
  using eprosima::fastrtps::rtps::Locator_t;
  auto& builtin = qos.wire_protocol().builtin;
  builtin.initialPeersList.clear();
  for (const auto& address : peers) {
    Locator_t peer;
    peer.kind = LOCATOR_KIND_UDPv4;
    IPLocator::setIPv4(peer, address);
    builtin.initialPeersList.push_back(peer);  // port 0: the well-known ports
  }
  Locator_t any;
  any.kind = LOCATOR_KIND_UDPv4;
  IPLocator::setIPv4(any, "0.0.0.0");
  builtin.metatrafficUnicastLocatorList.clear();
  builtin.metatrafficUnicastLocatorList.push_back(any);
  builtin.metatrafficMulticastLocatorList.clear();
}

}  // namespace lamina::core
