// `lamina echo TOPIC`: samples of any Lamina topic as JSON lines, knowing only what discovery
// announces (topic and type names) and the IDL type table.
#pragma once

#include <ostream>
#include <string>

namespace lamina::verbs {

struct EchoOptions {
  std::string topic;
  int domain = -1;          // -1: $LAMINA_DOMAIN, else 0
  long count = 0;           // stop after this many samples; 0: until the timeout
  double timeout_s = 10.0;  // in all
  bool meta = false;        // wrap each sample with topic, type and source timestamp
  std::string profile = "loopback";
  std::string type;               // known type: read at once, no discovery of the writer first
  std::string qos = "telemetry";  // with `type`: the reader's QoS intent (qos/lamina.xml)
};

// 0 done; 1 fewer samples than `count` or no writer within the timeout; 2 (core::Error) a type
// or QoS intent that Lamina does not have.
int run_echo(const EchoOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::verbs
