// A volume served by the volume component reaches a process that joins late and is rebuilt
// identical (checksum and geometry), with no shared file system. Real processes, real DDS.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "lamina/volume/phantom_files.hpp"
#include "lamina/volume/volume_io.hpp"
#include "process.hpp"

using namespace std::chrono_literals;
using lamina::testing::ChildProcess;

namespace {
const std::string kComposition = std::string(LAMINA_SOURCE_DIR) + "/apps/compositions/volume.yaml";

bool wait_for_file(const std::string& path, std::chrono::seconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    if (std::filesystem::exists(path) && std::filesystem::file_size(path) > 0) return true;
    std::this_thread::sleep_for(10ms);
  }
  return false;
}
}  // namespace

TEST(VolumeTransfer, LateJoinerInAnotherProcessRebuildsTheIdenticalVolume) {
  const auto dir = lamina::testing::temp_dir("volume-late");
  const int domain = lamina::testing::test_domain("volume-late");
  const std::string prefix = "lamina/test/volume_" + std::to_string(domain);
  ChildProcess server(
      {LAMINA_EXE, "run", kComposition, "--only", "volume", "--domain", std::to_string(domain),
       "--set", "volume.topic_prefix=" + prefix, "--set",
       "volume.timing_out=" + dir + "/published.json", "--duration", "120", "--log-level", "warn"},
      dir + "/server.log");
  // The receiver starts only once every chunk has been written: it must be served from history.
  ASSERT_TRUE(wait_for_file(dir + "/published.json", 60s)) << server.log();
  ChildProcess sink(
      {LAMINA_EXE, "run", kComposition, "--only", "sink", "--domain", std::to_string(domain),
       "--set", "sink.topic_prefix=" + prefix, "--set", "sink.summary=" + dir + "/summary.json",
       "--set", "sink.save=" + dir + "/received.nrrd", "--log-level", "warn"},
      dir + "/sink.log");
  const auto rc = sink.wait(90s);
  ASSERT_TRUE(rc.has_value()) << "sink hung: " << sink.log();
  ASSERT_EQ(*rc, 0) << sink.log() << server.log();

  // Independent reference: the same phantom generated here, in this process.
  const auto reference = lamina::volume::generate_phantom(lamina::volume::PhantomOptions{});
  const auto summary = nlohmann::json::parse(lamina::testing::read_file(dir + "/summary.json"));
  EXPECT_TRUE(summary.at("ok").get<bool>());
  EXPECT_EQ(summary.at("received_checksum").get<std::string>(), reference.checksum());
  EXPECT_EQ(summary.at("checksum").get<std::string>(), reference.checksum());

  const auto saved = lamina::volume::load_volume(dir + "/received.nrrd");
  EXPECT_EQ(saved.checksum(), reference.checksum());
  EXPECT_EQ(saved.dims(), reference.dims());
  EXPECT_TRUE(saved.origin_mm().isApprox(reference.origin_mm(), 1e-9));
  EXPECT_TRUE(saved.spacing_mm().isApprox(reference.spacing_mm(), 1e-9));
  EXPECT_TRUE(saved.direction().isApprox(reference.direction(), 1e-9));
}

TEST(VolumeTransfer, ComposedRunDeliversAndVerifiesTheVolume) {
  const auto dir = lamina::testing::temp_dir("volume-composed");
  const int domain = lamina::testing::test_domain("volume-composed");
  ChildProcess p({LAMINA_EXE, "run", kComposition, "--domain", std::to_string(domain), "--set",
                  "volume.topic_prefix=lamina/test/vc_" + std::to_string(domain), "--set",
                  "sink.topic_prefix=lamina/test/vc_" + std::to_string(domain), "--set",
                  "sink.summary=" + dir + "/summary.json", "--log-level", "warn"},
                 dir + "/log");
  const auto rc = p.wait(90s);
  ASSERT_TRUE(rc.has_value()) << p.log();
  ASSERT_EQ(*rc, 0) << p.log();
  const auto summary = nlohmann::json::parse(lamina::testing::read_file(dir + "/summary.json"));
  EXPECT_EQ(summary.at("received_checksum"), summary.at("checksum"));
  EXPECT_EQ(summary.at("dims"), nlohmann::json({200, 200, 167}));
}

TEST(VolumeTransfer, UnreadableVolumeIsAParameterErrorNamingTheFile) {
  const auto dir = lamina::testing::temp_dir("volume-bad");
  std::ofstream(dir + "/broken.nii.gz") << "not a nifti file";
  ChildProcess p({LAMINA_EXE, "run", kComposition, "--only", "volume", "--domain", "3", "--set",
                  "volume.source=file", "--set", "volume.path=" + dir + "/broken.nii.gz"},
                 dir + "/log");
  const auto rc = p.wait(30s);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 2);
  const auto log = p.log();
  EXPECT_NE(log.find("parameter 'path' cannot be loaded"), std::string::npos) << log;
  EXPECT_NE(log.find("broken.nii.gz"), std::string::npos) << log;
}
