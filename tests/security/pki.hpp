// The demo PKI for the security tests: scripts/security run once per test process into its
// own temporary folder (a few seconds), so no test depends on out/security being there.
#pragma once

#include <string>

namespace lamina::testing {

// The folder made by `scripts/security --out` for this process; `name` gives another,
// independent PKI (its own CA), e.g. to play a participant from another deployment.
const std::string& security_dir(const std::string& name = "pki");

}  // namespace lamina::testing
