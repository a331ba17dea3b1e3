#include "discovery.hpp"

#include <sstream>

#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>

#include "lamina/verbs/common.hpp"

namespace lamina::verbs {

std::string guid_string(const rtps::GUID_t& g) {
  std::ostringstream os;
  os << g;
  return os.str();
}

core::HostOptions tool_options(int domain, const std::string& profile,
                               fdds::DomainParticipantListener* listener, const std::string& name) {
  core::HostOptions o;
  o.domain_id = resolve_domain(domain);
  o.participant_profile = profile;
  o.participant_listener = listener;
  o.participant_name = name;
  o.heartbeats = false;
  o.security = core::security_from_environment("console");
  return o;
}

const char* durability_name(fdds::DurabilityQosPolicyKind k) {
  switch (k) {
    case fdds::VOLATILE_DURABILITY_QOS:
      return "volatile";
    case fdds::TRANSIENT_LOCAL_DURABILITY_QOS:
      return "transient_local";
    default:
      return "durable";
  }
}

}  // namespace lamina::verbs
