// The static discovery peer list (`lamina --peers`, $LAMINA_PEERS): addresses in order, and a
// clear error naming the entry for anything else.
#include <gtest/gtest.h>

#include <cstdlib>

#include "lamina/core/discovery_peers.hpp"
#include "lamina/core/errors.hpp"

using lamina::core::parse_discovery_peers;

TEST(DiscoveryPeers, ParsesAddressesInOrderIgnoringSpaces) {
  EXPECT_EQ(parse_discovery_peers("10.231.0.1, 10.231.0.2 ,10.231.0.3"),
            (std::vector<std::string>{"10.231.0.1", "10.231.0.2", "10.231.0.3"}));
  EXPECT_EQ(parse_discovery_peers("192.168.1.20"), (std::vector<std::string>{"192.168.1.20"}));
  EXPECT_TRUE(parse_discovery_peers("").empty());
  EXPECT_TRUE(parse_discovery_peers("  ").empty());
}

TEST(DiscoveryPeers, AnythingButAnIpv4AddressIsAnErrorNamingTheEntry) {
  const std::pair<const char*, const char*> bad[] = {
      {"10.0.0.1,,10.0.0.2", "entry 2 ''"},
      {"10.0.0.1,", "entry 2 ''"},
      {"robot-pc", "entry 1 'robot-pc'"},
      {"10.0.0.1:7400", "entry 1 '10.0.0.1:7400'"},
      {"10.0.0.256", "entry 1 '10.0.0.256'"},
      {"::1", "entry 1 '::1'"},
      {"10.0.0.1;10.0.0.2", "entry 1 '10.0.0.1;10.0.0.2'"}};
  for (const auto& [list, says] : bad) {
    try {
      parse_discovery_peers(list);
      ADD_FAILURE() << "accepted '" << list << "'";
    } catch (const lamina::core::Error& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  }
}

TEST(DiscoveryPeers, ComeFromTheEnvironment) {
  ::setenv("LAMINA_PEERS", "10.1.2.3,10.1.2.4", 1);
  EXPECT_EQ(lamina::core::discovery_peers_from_environment(),
            (std::vector<std::string>{"10.1.2.3", "10.1.2.4"}));
  ::setenv("LAMINA_PEERS", "10.1.2.x", 1);
  EXPECT_THROW(lamina::core::discovery_peers_from_environment(), lamina::core::Error);
  ::unsetenv("LAMINA_PEERS");
  EXPECT_TRUE(lamina::core::discovery_peers_from_environment().empty());
}
