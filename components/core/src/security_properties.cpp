#include "security_properties.hpp"

#include <cstdlib>
#include <string>

namespace lamina::core {

void add_security_properties(eprosima::fastdds::dds::DomainParticipantQos& qos,
                             const SecurityFiles& files) {
  auto& props = qos.properties().properties();
  const auto set = [&props](const std::string& name, const std::string& value) {
    props.emplace_back(name, value);
  };
  set("dds.sec.auth.plugin", "builtin.PKI-DH");
  set("dds.sec.auth.builtin.PKI-DH.identity_ca", file_uri(files.identity_ca));
  set("dds.sec.auth.builtin.PKI-DH.identity_certificate", file_uri(files.identity_certificate));
  set("dds.sec.auth.builtin.PKI-DH.private_key", file_uri(files.private_key));
  set("dds.sec.access.plugin", "builtin.Access-Permissions");
  set("dds.sec.access.builtin.Access-Permissions.permissions_ca", file_uri(files.permissions_ca));
  set("dds.sec.access.builtin.Access-Permissions.governance", file_uri(files.governance));
  set("dds.sec.access.builtin.Access-Permissions.permissions", file_uri(files.permissions));
  set("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  if (const char* log = std::getenv("LAMINA_SECURITY_LOG"); log && *log) {
    set("dds.sec.log.plugin", "builtin.DDS_LogTopic");
    set("dds.sec.log.builtin.DDS_LogTopic.logging_level", "DEBUG_LEVEL");
    set("dds.sec.log.builtin.DDS_LogTopic.log_file", log);
  }
}

}  // namespace lamina::core
