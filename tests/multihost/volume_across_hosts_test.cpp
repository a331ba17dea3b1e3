// A volume served on one "PC" reaches a process on another, across a real (virtual) network
// link, and is rebuilt identical. Two network namespaces joined by a veth pair, the `lan`
// participant profile (UDP only, multicast discovery), no shared memory path between them.
#include <gtest/gtest.h>

#include <filesystem>
#include <thread>

#include <nlohmann/json.hpp>

#include "lamina/imaging/phantom.hpp"
#include "netns.hpp"
#include "process.hpp"

using namespace std::chrono_literals;
using lamina::testing::ChildProcess;
using lamina::testing::NetnsLab;

namespace {
const std::string kComposition = std::string(LAMINA_SOURCE_DIR) + "/apps/compositions/volume.yaml";

std::vector<std::string> concat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}
}  // namespace

TEST(AcrossHosts, VolumeReachesAnotherHostIdentical) {
  std::string why;
  if (!NetnsLab::available(&why)) GTEST_SKIP() << why;
  NetnsLab lab("v", 2);
  ASSERT_TRUE(lab.ok()) << lab.error();
  const auto dir = lamina::testing::temp_dir("netns-volume");
  const std::vector<std::string> run = {LAMINA_EXE, "run", kComposition,  "--profile", "lan",
                                        "--domain", "9",   "--log-level", "warn"};
  ChildProcess server(
      concat(lab.exec_in(0), concat(run, {"--only", "volume", "--duration", "120"})),
      dir + "/server.log");
  ChildProcess sink(concat(lab.exec_in(1), concat(run, {"--only", "sink", "--set",
                                                        "sink.summary=" + dir + "/summary.json"})),
                    dir + "/sink.log");
  const auto rc = sink.wait(120s);
  ASSERT_TRUE(rc.has_value()) << "sink hung: " << sink.log();
  ASSERT_EQ(*rc, 0) << sink.log() << server.log();
  const auto summary = nlohmann::json::parse(lamina::testing::read_file(dir + "/summary.json"));
  const auto reference = lamina::imaging::generate_phantom(lamina::imaging::PhantomOptions{});
  EXPECT_EQ(summary.at("received_checksum").get<std::string>(), reference.checksum());
  // The bytes really crossed the link (no shared-memory shortcut between the namespaces).
  EXPECT_GT(lab.rx_bytes(1),
            static_cast<long long>(reference.voxel_count() * sizeof(std::int16_t)));
}
