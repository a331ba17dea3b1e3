// The distributed deployment under DDS Security (issue 12): the lab bench on the three
// namespace PCs of bench_across_hosts_test (planning, tracker, robot), one process per
// component, each with its own role's identity and permissions (scripts/security), discovery by
// multicast over the switch. It must give the composed plan and final arm pose, and every
// process must say it runs secure as its role.
//
// DISABLED: on Debian's Fast DDS 2.9.1 it failed in all 7 runs of 2026-12-18 (with fuzzers at
// nice 19 on both cores) and in 1 of 4 on a quiet machine earlier, so it stays out of CI until
// that is solved. The secure deployment is tested one process per role on loopback instead
// (tests/security/secure_bench_test.cpp). Run it with
//   build/tests/lamina_multihost_tests --gtest_also_run_disabled_tests --gtest_filter='SecureAcross*'
// What fails, in each run a different pair of participants A -> B, sometimes on one PC:
// - Seen (one run with a per-reader trace of discovered and matched writers): B discovered
//   none of A's writers, and matched every writer it did discover on the same topics.
// - Seen (every run with LAMINA_FASTDDS_LOG=warning): B prints "[SECURITY_CRYPTO Warning] No
//   key material yet -> lookup_reader" at A's publishing rate for the whole run, so A keeps
//   sending protected submessages to B.
// - What that warning says (AESGCMGMAC_Transform.cpp of 2.9.1): B found the key of the A writer
//   that sent the submessage, then, looking for its own reader the submessage is for, passed a
//   local reader that holds no remote key at all. It does not by itself name the missing key.
//   That B has A's writer key but never discovers A's writers points at the writer-to-reader
//   crypto tokens or A's protected discovery data never being applied at B. Not proven.
// - Fast DDS sends crypto tokens once, on a reliable volatile channel. SecurityManager drops
//   participant tokens silently when B knows A but has not registered A's crypto yet
//   (SecurityManager.cpp ~1716). participant_authorized registers it before it matches that
//   channel, so this needs an earlier match; whether it happens here is not shown.
//   Re-creating B's readers cannot help (they never see A's writers); a new handshake between
//   the two participants might.
// The symptom: a monitor that refuses re-arm ("no heartbeat ever from component X"), or a
// planner that never plans. B was a monitor in all 7 (once the planner too): the monitors read
// every component's heartbeat, so they notice. A was a component started before B.
// Tried without effect (each failed the same way): starting the processes 1.5 s apart instead
// of at once; the monitors' check thread at normal priority instead of SCHED_FIFO; re-creating
// a reader that had discovered a writer but not matched it (it never had such a writer).
#include <gtest/gtest.h>

#include "bench_pcs.hpp"
#include "pki.hpp"
#include "process.hpp"

using namespace lamina::testing;


TEST(SecureAcrossHosts, DISABLED_BenchOnThreePcsWithDdsSecurityGivesTheComposedPlanAndMotion) {
  std::string why;
  if (!NetnsLab::available(&why)) GTEST_SKIP() << why;
  NetnsLab lab("s", 3);
  ASSERT_TRUE(lab.ok()) << lab.error();
  const auto dir = temp_dir("netns-secure");
  const BenchScene sc = make_bench_scene(dir);
  const std::string pki = "LAMINA_SECURITY_DIR=" + security_dir();

  BenchDeployment composed_dep;
  composed_dep.tag = "secure_composed";
  composed_dep.env = {pki};
  const BenchOutcome composed = run_bench(sc, composed_dep);
  ASSERT_EQ(composed.execute_rc, 0) << "composed run: " << composed.state << "\n" << read_file(composed.dir + "/execute.log");

  BenchDeployment dep = bench_across_pcs(lab, "secure_across");
  dep.env = {pki};
  const BenchOutcome across = run_bench(sc, dep);
  std::string logs;
  for (const auto& name : bench_components()) logs += "--- " + name + "\n" + read_file(across.dir + "/" + name + ".log");
  ASSERT_EQ(across.execute_rc, 0) << "secure run across PCs: " << across.state << "\n" << read_file(across.dir + "/execute.log") << logs;
  EXPECT_EQ(across.state, "completed");
  const std::pair<const char*, const char*> roles[] = {{"volume", "volume"}, {"sampler", "sampler"}, {"planner", "planner"},
                                                       {"ur5", "ur5_adapter"}, {"tracker", "ndi_adapter"}, {"monitor", "safety_monitor"}};
  for (const auto& [name, role] : roles) {
    EXPECT_NE(read_file(across.dir + "/" + name + ".log").find("DDS Security as role '" + std::string(role) + "'"), std::string::npos) << name;
  }
  ASSERT_FALSE(composed.plan_hash.empty());
  EXPECT_EQ(across.plan_hash, composed.plan_hash) << "the same inputs planned differently across hosts";
  EXPECT_LT((across.final_tcp_m - composed.final_tcp_m).norm(), 1e-6)
      << "final TCP " << across.final_tcp_m.transpose() << " vs composed " << composed.final_tcp_m.transpose();
  // The PCs talked over their cables.
  EXPECT_GT(lab.rx_bytes(0), 1000000);
  EXPECT_GT(lab.rx_bytes(2), 1000000);
}
