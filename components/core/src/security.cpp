#include "lamina/core/security.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <set>

#include "lamina/core/errors.hpp"

namespace lamina::core {

namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::string env_or_empty(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

}  // namespace

const std::vector<std::string>& security_roles() {
  static const std::vector<std::string> roles = {
      "volume",  "roi",         "sampler",     "registration",
      "planner", "ur5_adapter", "ndi_adapter", "safety_monitor",
      "console", "recorder",    "bench"};
  return roles;
}

std::string security_role_for(const std::vector<std::string>& component_types) {
  const std::set<std::string> types(component_types.begin(), component_types.end());
  if (types.size() != 1) return "bench";
  const std::string& type = *types.begin();
  const auto& roles = security_roles();
  if (std::find(roles.begin(), roles.end(), type) == roles.end()) {
    throw Error("component type '" + type + "' has no security role (roles: " + joined(roles) +
                "); choose one with --security-role");
  }
  return type;
}

std::optional<SecurityOptions> security_from_environment(const std::string& default_role) {
  const std::string dir = env_or_empty("LAMINA_SECURITY_DIR");
  if (dir.empty()) return std::nullopt;
  const std::string role = env_or_empty("LAMINA_SECURITY_ROLE");
  return SecurityOptions{dir, role.empty() ? default_role : role};
}

SecurityFiles resolve_security_files(const SecurityOptions& options) {
  namespace fs = std::filesystem;
  const auto& roles = security_roles();
  if (std::find(roles.begin(), roles.end(), options.role) == roles.end()) {
    throw Error("unknown security role '" + options.role + "' (roles: " + joined(roles) + ")");
  }
  if (options.dir.empty())
    throw Error("no security directory given (make one with scripts/security)");
  std::error_code ec;
  const fs::path dir = fs::absolute(options.dir, ec).lexically_normal();
  if (ec || !fs::is_directory(dir)) {
    throw Error("security directory '" + options.dir +
                "' does not exist (make it with scripts/security --out " + options.dir + ")");
  }
  const auto need = [&dir](const fs::path& relative) {
    const fs::path p = dir / relative;
    if (!fs::is_regular_file(p)) {
      throw Error("security file '" + p.string() +
                  "' does not exist (remake the folder with scripts/security --out " +
                  dir.string() + ")");
    }
    return p.string();
  };
  SecurityFiles f;
  f.identity_ca = need("ca/ca_cert.pem");
  f.permissions_ca = f.identity_ca;
  f.governance = need("governance.p7s");
  f.identity_certificate = need(fs::path(options.role) / "cert.pem");
  f.private_key = need(fs::path(options.role) / "key.pem");
  f.permissions = need(fs::path(options.role) / "permissions.p7s");
  return f;
}

std::string file_uri(const std::string& absolute_path) { return "file://" + absolute_path; }

}  // namespace lamina::core
