// The DDS Security plugins of Fast DDS 2.9 switched on for one participant: the nine
// properties of the builtin PKI-DH, Access-Permissions and AES-GCM-GMAC plugins
// (../shared/docs/reference/fastdds.md, section 2.2). Internal to lamina_core_dds.
#pragma once

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include "lamina/core/security.hpp"

namespace lamina::core {

// Adds the plugin properties for `files` (absolute paths) to `qos`. With $LAMINA_SECURITY_LOG
// set to a file, the plugins' own log (why a handshake or a permission check failed) goes
// there too: without it Fast DDS only reports that the participant could not be created.
void add_security_properties(eprosima::fastdds::dds::DomainParticipantQos& qos,
                             const SecurityFiles& files);

}  // namespace lamina::core
