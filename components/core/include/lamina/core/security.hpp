// DDS Security identities (issue 12): which files a participant uses for a role, checked here
// before Fast DDS sees them, because Fast DDS only says "cannot create participant". No DDS in
// this unit; the host turns the files into participant properties (host.cpp).
//
// Security is per participant, so one identity per process: a split run (`lamina run --only X`)
// uses the role of X's component type, a composed run the "bench" role, the terminal tools the
// "console" role, the flight recorder "recorder", a replay onto DDS "bench". The folder is made by
// scripts/security (layout in security/README.md):
//   DIR/ca/ca_cert.pem  DIR/governance.p7s  DIR/<role>/{cert.pem,key.pem,permissions.p7s}
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace lamina::core {

struct SecurityOptions {
  std::string dir;  // made by scripts/security; relative paths are taken from the working directory
  std::string role;  // one of security_roles()
};

// Absolute paths of everything a secure participant loads.
struct SecurityFiles {
  std::string identity_ca;
  std::string identity_certificate;
  std::string private_key;
  std::string permissions_ca;
  std::string governance;
  std::string permissions;
};

// Every role scripts/security makes an identity for: the component types, "console" (the
// operator's tools), "recorder" (reads everything) and "bench" (every component in one process).
const std::vector<std::string>& security_roles();

// The role of a process hosting components of these types: the types' own role when they all
// share one (a split run), "bench" when they are several (a composed run). Throws Error when
// the one type has no role.
std::string security_role_for(const std::vector<std::string>& component_types);

// $LAMINA_SECURITY_DIR (nullopt when unset or empty: plain DDS) with the role
// $LAMINA_SECURITY_ROLE, else `default_role`.
std::optional<SecurityOptions> security_from_environment(const std::string& default_role);

// The role's files, absolute. Throws Error naming the unknown role or the first missing file.
SecurityFiles resolve_security_files(const SecurityOptions& options);

// "file://" + absolute path: the only URI form Fast DDS 2.9's plugins accept.
std::string file_uri(const std::string& absolute_path);

}  // namespace lamina::core
