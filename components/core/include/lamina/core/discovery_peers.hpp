// Static unicast discovery for deployments across PCs: each participant announces itself to a
// fixed list of hosts instead of by multicast. No DDS in this unit; the host puts the list into
// the participant's QoS (discovery_peers_qos.cpp).
//
// Why it exists: with DDS Security on Debian's Fast DDS 2.9.1, multicast discovery over the
// namespace PCs left a pair of participants that never matched in most runs, while the same
// processes with unicast discovery matched every time (docs/BENCHMARKS.md, "Secure across PCs").
// It is also what a hospital network that filters multicast needs.
#pragma once

#include <string>
#include <vector>

namespace lamina::core {

// "10.0.0.1,10.0.0.2" -> the addresses, in order. Spaces around entries are ignored. Throws
// lamina::core::Error naming the entry for anything that is not a dotted IPv4 address
// (an empty entry, a name, a port). An empty list gives an empty vector.
std::vector<std::string> parse_discovery_peers(const std::string& list);

// $LAMINA_PEERS parsed (empty when unset); `lamina --peers` sets it for the whole command.
std::vector<std::string> discovery_peers_from_environment();

}  // namespace lamina::core
