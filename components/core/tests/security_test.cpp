// Which identity a process uses and how a bad security folder is reported (no DDS here; the
// plugins themselves are exercised in tests/security).
#include "lamina/core/security.hpp"

#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "lamina/core/errors.hpp"

namespace fs = std::filesystem;
using lamina::core::Error;
using lamina::core::SecurityOptions;

namespace {

fs::path fake_security_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("lamina-security-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "ca");
  fs::create_directories(dir / "planner");
  for (const char* f : {"ca/ca_cert.pem", "governance.p7s", "planner/cert.pem", "planner/key.pem",
                        "planner/permissions.p7s"}) {
    std::ofstream(dir / f) << "x";
  }
  return dir;
}

std::string error_of(const SecurityOptions& o) {
  try {
    lamina::core::resolve_security_files(o);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(SecurityRole, OneComponentTypeUsesItsOwnRoleSeveralUseTheBench) {
  EXPECT_EQ(lamina::core::security_role_for({"planner"}), "planner");
  EXPECT_EQ(lamina::core::security_role_for({"safety_monitor", "safety_monitor"}),
            "safety_monitor");
  EXPECT_EQ(lamina::core::security_role_for({"volume", "roi", "planner"}), "bench");
  EXPECT_THROW(lamina::core::security_role_for({"probe_sink"}), Error);
}

TEST(SecurityFiles, ResolvesAbsolutePathsOfTheRole) {
  const auto dir = fake_security_dir("ok");
  const auto f = lamina::core::resolve_security_files({dir.string(), "planner"});
  EXPECT_EQ(f.identity_certificate, (dir / "planner/cert.pem").string());
  EXPECT_EQ(f.permissions, (dir / "planner/permissions.p7s").string());
  EXPECT_EQ(f.identity_ca, f.permissions_ca);
  EXPECT_EQ(lamina::core::file_uri(f.governance), "file://" + (dir / "governance.p7s").string());
}

TEST(SecurityFiles, UnknownRoleAndMissingFilesAreNamed) {
  const auto dir = fake_security_dir("bad");
  EXPECT_NE(error_of({dir.string(), "janitor"}).find("unknown security role 'janitor'"),
            std::string::npos);
  EXPECT_NE(error_of({(dir / "nope").string(), "planner"}).find("does not exist"),
            std::string::npos);
  // The roi role's identity was never made in this folder.
  EXPECT_NE(error_of({dir.string(), "roi"}).find((dir / "roi/cert.pem").string()),
            std::string::npos);
  fs::remove(dir / "planner/permissions.p7s");
  EXPECT_NE(error_of({dir.string(), "planner"}).find((dir / "planner/permissions.p7s").string()),
            std::string::npos);
}

TEST(SecurityEnvironment, UnsetMeansPlainAndTheRoleCanBeForced) {
  ::unsetenv("LAMINA_SECURITY_DIR");
  ::unsetenv("LAMINA_SECURITY_ROLE");
  EXPECT_FALSE(lamina::core::security_from_environment("console"));
  ::setenv("LAMINA_SECURITY_DIR", "/some/dir", 1);
  auto o = lamina::core::security_from_environment("console");
  ASSERT_TRUE(o);
  EXPECT_EQ(o->dir, "/some/dir");
  EXPECT_EQ(o->role, "console");
  ::setenv("LAMINA_SECURITY_ROLE", "planner", 1);
  EXPECT_EQ(lamina::core::security_from_environment("console")->role, "planner");
  ::unsetenv("LAMINA_SECURITY_DIR");
  ::unsetenv("LAMINA_SECURITY_ROLE");
}
