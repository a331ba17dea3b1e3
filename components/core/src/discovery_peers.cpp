#include "lamina/core/discovery_peers.hpp"

#include <arpa/inet.h>

#include <cstdlib>

#include "lamina/core/errors.hpp"

namespace lamina::core {

namespace {
std::string trimmed(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}
}  // namespace

std::vector<std::string> parse_discovery_peers(const std::string& list) {
  std::vector<std::string> peers;
  if (trimmed(list).empty()) return peers;
  std::size_t start = 0;
  for (int index = 1;; ++index) {
    const std::size_t comma = list.find(',', start);
    const std::string entry =
        trimmed(list.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    in_addr parsed{};
    if (entry.empty() || ::inet_pton(AF_INET, entry.c_str(), &parsed) != 1) {
      throw Error("discovery peers: entry " + std::to_string(index) + " '" + entry + "' of '" +
                  list +
                  "' is not an IPv4 address (a comma-separated list like 10.0.0.1,10.0.0.2)");
    }
    peers.push_back(entry);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return peers;
}

std::vector<std::string> discovery_peers_from_environment() {
  const char* v = std::getenv("LAMINA_PEERS");
  return parse_discovery_peers(v ? v : "");
}

}  // namespace lamina::core
