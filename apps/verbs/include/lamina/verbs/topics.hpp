// `lamina topics`: the topics seen on the domain, with their types and endpoints, knowing only
// what discovery announces.
#pragma once

#include <ostream>
#include <string>

namespace lamina::verbs {

struct TopicsOptions {
  int domain = -1;      // -1: $LAMINA_DOMAIN, else 0
  double wait_s = 2.0;  // how long to listen for discovery
  bool json = false;
  std::string profile = "loopback";
};

int run_topics(const TopicsOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::verbs
