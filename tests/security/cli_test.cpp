// The security switch of the `lamina` command: a secure split run of probe.yaml, and the bad
// inputs (no folder, unknown role, a component type without a role, a missing key), each a
// one-line `error:` naming what is wrong and exit code 2.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include "pki.hpp"
#include "process.hpp"

using namespace std::chrono_literals;
using lamina::testing::ChildProcess;

namespace {

const std::string kProbe = std::string(LAMINA_SOURCE_DIR) + "/apps/compositions/probe.yaml";

struct Result {
  std::optional<int> rc;
  std::string log;
};

Result run(const std::vector<std::string>& args, const std::string& log) {
  std::vector<std::string> argv = {LAMINA_EXE};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildProcess p(argv, log);
  Result r;
  r.rc = p.wait(30s);
  r.log = p.log();
  return r;
}

}  // namespace

TEST(SecureCli, ProbeRunsSplitWithDdsSecurity) {
  const auto dir = lamina::testing::temp_dir("secure-cli-probe");
  const std::string domain = std::to_string(lamina::testing::test_domain("secure-cli-probe"));
  const std::string pki = lamina::testing::security_dir();
  // probe_source/probe_sink have no role of their own: both processes use the bench identity.
  ChildProcess sink(
      {LAMINA_EXE, "run", kProbe, "--only", "sink", "--domain", domain, "--security", pki,
       "--security-role", "bench", "--set", "source.count=100", "--set", "sink.expect=100"},
      dir + "/sink.log");
  ChildProcess source({LAMINA_EXE, "run", kProbe, "--only", "source", "--domain", domain,
                       "--security", pki, "--security-role", "bench", "--set", "source.count=100",
                       "--set", "sink.expect=100", "--set", "source.exit_when_done=true"},
                      dir + "/source.log");
  EXPECT_EQ(sink.wait(60s), 0) << sink.log();
  EXPECT_EQ(source.wait(60s), 0) << source.log();
  EXPECT_NE(sink.log().find("DDS Security as role 'bench'"), std::string::npos) << sink.log();
}

TEST(SecureCli, ASecureProbeSinkDoesNotHearAPlainSource) {
  const auto dir = lamina::testing::temp_dir("secure-cli-mixed");
  const std::string domain = std::to_string(lamina::testing::test_domain("secure-cli-mixed"));
  ChildProcess sink({LAMINA_EXE, "run", kProbe, "--only", "sink", "--domain", domain, "--security",
                     lamina::testing::security_dir(), "--security-role", "bench", "--set",
                     "sink.timeout_s=6", "--set", "sink.expect=50"},
                    dir + "/sink.log");
  ChildProcess source({LAMINA_EXE, "run", kProbe, "--only", "source", "--domain", domain, "--set",
                       "source.count=50", "--duration", "8"},
                      dir + "/source.log");
  const auto rc = sink.wait(30s);
  EXPECT_TRUE(rc && *rc != 0) << "the secure sink got the plain source's samples:\n" << sink.log();
  source.wait(30s);
}

TEST(SecureCli, TheFlightRecorderRecordsASecureRun) {
  const auto dir = lamina::testing::temp_dir("secure-cli-record");
  const std::string domain = std::to_string(lamina::testing::test_domain("secure-cli-record"));
  // The recorder is its own participant in the run's process, with the "recorder" identity.
  const auto r =
      run({"run", kProbe, "--domain", domain, "--security", lamina::testing::security_dir(),
           "--record", dir + "/run.db", "--set", "source.count=100", "--set", "sink.expect=100"},
          dir + "/run.log");
  EXPECT_EQ(r.rc, 0) << r.log;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.log, m, std::regex("recorded ([0-9]+) samples"))) << r.log;
  EXPECT_GE(std::stoi(m[1].str()), 100) << r.log;
}

TEST(SecureCli, BadSecurityInputIsAClearErrorWithExitCode2) {
  const auto dir = lamina::testing::temp_dir("secure-cli-bad");
  const std::string pki = lamina::testing::security_dir();

  auto r =
      run({"run", kProbe, "--security", dir + "/nowhere", "--duration", "1"}, dir + "/nowhere.log");
  EXPECT_EQ(r.rc, 2) << r.log;
  EXPECT_NE(r.log.find("error: security directory '" + dir + "/nowhere' does not exist"),
            std::string::npos)
      << r.log;

  r = run({"run", kProbe, "--security", pki, "--security-role", "janitor", "--duration", "1"},
          dir + "/role.log");
  EXPECT_EQ(r.rc, 2) << r.log;
  EXPECT_NE(r.log.find("error: unknown security role 'janitor'"), std::string::npos) << r.log;

  // Peers that are not addresses, or peers off this machine for a loopback run.
  r = run({"--peers", "10.0.0.1,robot-pc", "run", kProbe, "--duration", "1"}, dir + "/peers.log");
  EXPECT_EQ(r.rc, 2) << r.log;
  EXPECT_NE(r.log.find("error: --peers: discovery peers: entry 2 'robot-pc'"), std::string::npos)
      << r.log;
  r = run({"--peers", "10.0.0.1", "run", kProbe, "--duration", "1"}, dir + "/peers_loopback.log");
  EXPECT_EQ(r.rc, 2) << r.log;
  EXPECT_NE(r.log.find("error: discovery peer 10.0.0.1 is not on this machine, and profile "
                       "'loopback' stays on 127.0.0.1"),
            std::string::npos)
      << r.log;

  r = run({"run", kProbe, "--security", pki, "--only", "sink", "--duration", "1"},
          dir + "/type.log");
  EXPECT_EQ(r.rc, 2) << r.log;
  EXPECT_NE(r.log.find("error: component type 'probe_sink' has no security role"),
            std::string::npos)
      << r.log;

  // A copy of the folder whose bench key went missing: the error names that file.
  const std::string broken = dir + "/broken";
  std::filesystem::copy(pki, broken, std::filesystem::copy_options::recursive);
  std::filesystem::remove(broken + "/bench/key.pem");
  r = run({"run", kProbe, "--security", broken, "--duration", "1"}, dir + "/key.log");
  EXPECT_EQ(r.rc, 2) << r.log;
  EXPECT_NE(r.log.find("error: security file '" + broken + "/bench/key.pem' does not exist"),
            std::string::npos)
      << r.log;

  // A key that is not the certificate's: Fast DDS refuses the participant; still exit 2.
  std::filesystem::copy_file(pki + "/planner/key.pem", broken + "/bench/key.pem");
  r = run({"run", kProbe, "--security", broken, "--duration", "1"}, dir + "/wrongkey.log");
  EXPECT_EQ(r.rc, 2) << r.log;
  EXPECT_NE(r.log.find("error: cannot create a DDS participant"), std::string::npos) << r.log;
  EXPECT_NE(r.log.find("security role 'bench'"), std::string::npos) << r.log;
}
