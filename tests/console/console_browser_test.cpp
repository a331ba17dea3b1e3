// The console in a real browser: `lamina run bench.yaml --only volume roi sampler console` on
// loopback DDS (its own domain), Debian's chromium driven headless by playwright-core
// (components/console/web/tests/drive_console.mjs) loads the page, drags the box's handle with
// the mouse and presses STOP. The page side checks that the surface was re-rendered for the
// edit; this side checks on DDS that the console's BoundingBox arrived, that the roi answered it
// with a surface, and that the StopCommand arrived. The screenshot stays under the build dir.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>

#include "bench_run.hpp"
#include "imagingPubSubTypes.h"
#include "lamina/core/host.hpp"
#include "lamina/imaging/bounding_box.hpp"
#include "process.hpp"
#include "safetyPubSubTypes.h"
#include "test_components.hpp"

using namespace std::chrono_literals;

namespace lamina::testing {
namespace {

std::string wait_for_url(const std::string& url_file, ChildProcess& bench,
                         std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    std::string url;
    std::ifstream(url_file) >> url;
    if (!url.empty()) return url;
    if (bench.wait(0ms)) return "";  // exited
    std::this_thread::sleep_for(50ms);
  }
  return "";
}

TEST(ConsoleBrowser, DragTheBoxSeeTheSurfacePressStop) {
  const std::string dir = std::string(LAMINA_ARTEFACT_DIR) + "/console";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const int domain = test_domain("console-browser");

  ChildProcess phantom({LAMINA_EXE, "phantom", "--out", dir + "/ph"}, dir + "/phantom.log");
  ASSERT_EQ(phantom.wait(180s), 0) << phantom.log();
  const auto file_box = imaging::load_box_json(dir + "/ph/box.json");

  // The test's own participant: what arrives on the console's topics.
  core::ComponentRegistry registry;
  registry.add<Collector<lamina::BoundingBoxPubSubType>>("box_collector", "");
  registry.add<Collector<lamina::SurfaceMeshPubSubType>>("mesh_collector", "");
  registry.add<Collector<lamina::StopCommandPubSubType>>("stop_collector", "");
  core::HostOptions ho;
  ho.domain_id = domain;
  ho.participant_name = "console_browser_test";
  ho.heartbeats = false;
  core::Host host(ho);
  auto* boxes = dynamic_cast<Collector<lamina::BoundingBoxPubSubType>*>(&host.add(
      registry, {"boxes", "box_collector",
                 core::make_params({{"topic", "lamina/roi/box"}, {"profile", "command"}})}));
  auto* meshes = dynamic_cast<Collector<lamina::SurfaceMeshPubSubType>*>(&host.add(
      registry, {"meshes", "mesh_collector",
                 core::make_params({{"topic", "lamina/roi/mesh"}, {"profile", "latched"}})}));
  auto* stops = dynamic_cast<Collector<lamina::StopCommandPubSubType>*>(&host.add(
      registry, {"stops", "stop_collector",
                 core::make_params({{"topic", "lamina/safety/stop"}, {"profile", "safety"}})}));
  host.configure_all();
  host.start_all();

  const std::string url_file = dir + "/url";
  ChildProcess bench(
      {LAMINA_EXE, "run", std::string(LAMINA_SOURCE_DIR) + "/apps/compositions/bench.yaml",
       "--only", "volume", "roi", "sampler", "console", "--domain", std::to_string(domain), "--set",
       "volume.path=" + dir + "/ph/phantom.nrrd", "--set",
       "console.box_file=" + dir + "/ph/box.json", "--set", "console.url_file=" + url_file},
      dir + "/bench.log");
  const std::string url = wait_for_url(url_file, bench, 60s);
  ASSERT_FALSE(url.empty()) << bench.log();
  EXPECT_EQ(url.rfind("http://127.0.0.1:", 0), 0u)
      << "the console must bind loopback by default: " << url;
  EXPECT_NE(read_file(bench.log_path()).find("console: " + url), std::string::npos)
      << "the URL is printed";
  // The console's writers must be matched before the page acts, or the samples could pass us by.
  ASSERT_TRUE(boxes->wait_until([&] { return boxes->matched_writers >= 1; }, 30s)) << bench.log();
  ASSERT_TRUE(stops->wait_until([&] { return stops->matched_writers >= 1; }, 30s)) << bench.log();

  const std::string shot = dir + "/console.png";
  ChildProcess driver(
      {"/usr/bin/node",
       std::string(LAMINA_SOURCE_DIR) + "/components/console/web/tests/drive_console.mjs", "check",
       "--url", url, "--screenshot", shot, "--timeout-s", "120"},
      dir + "/driver.log");
  const auto rc = driver.wait(300s);
  std::cout << "page side: " << driver.log() << "\n";
  ASSERT_EQ(rc, 0) << driver.log() << "\n--- bench ---\n" << bench.log();
  nlohmann::json page;
  std::istringstream lines(driver.log());
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty() && line[0] == '{') page = nlohmann::json::parse(line);
  }
  ASSERT_TRUE(page.value("ok", false)) << driver.log();
  const auto revision = page["checks"]["box_revision"].get<std::uint32_t>();

  // DDS: the console's box edit, at the revision the page was told, moved from the file's box.
  ASSERT_TRUE(boxes->wait_until(
      [&] {
        for (const auto& b : boxes->samples)
          if (b.header().source().to_string() == "console" && b.revision() == revision) return true;
        return false;
      },
      10s))
      << boxes->samples.size() << " boxes seen";
  {
    std::lock_guard<std::mutex> lock(boxes->mutex());
    const lamina::BoundingBox* edit = nullptr;
    for (const auto& b : boxes->samples)
      if (b.header().source().to_string() == "console" && b.revision() == revision) edit = &b;
    ASSERT_NE(edit, nullptr);
    const Eigen::Vector3d centre_file =
        (file_box.T_image_box * Eigen::Vector4d((file_box.bounds_mm[0] + file_box.bounds_mm[1]) / 2,
                                                (file_box.bounds_mm[2] + file_box.bounds_mm[3]) / 2,
                                                (file_box.bounds_mm[4] + file_box.bounds_mm[5]) / 2,
                                                1))
            .head<3>();
    const Eigen::Vector3d centre_edit(edit->T_image_box().m()[3], edit->T_image_box().m()[7],
                                      edit->T_image_box().m()[11]);
    EXPECT_GT((centre_edit - centre_file).norm(), 0.2) << "the dragged box did not move";
    EXPECT_LT((centre_edit - centre_file).norm(), 100.0);
    for (int a = 0; a < 3; ++a) {
      const double side_file = (file_box.bounds_mm[2 * a + 1] - file_box.bounds_mm[2 * a]) *
                               file_box.T_image_box.block<3, 1>(0, a).norm();
      EXPECT_NEAR(edit->bounds_mm()[2 * a + 1] - edit->bounds_mm()[2 * a], side_file, 1e-3)
          << "a move keeps the size, axis " << a;
    }
  }
  // The resize: the console's box at that revision is longer or shorter in x, as the page said.
  const auto resized = page["checks"]["resize_revision"].get<std::uint32_t>();
  ASSERT_TRUE(boxes->wait_until(
      [&] {
        for (const auto& b : boxes->samples)
          if (b.header().source().to_string() == "console" && b.revision() == resized) return true;
        return false;
      },
      10s));
  {
    std::lock_guard<std::mutex> lock(boxes->mutex());
    for (const auto& b : boxes->samples) {
      if (b.header().source().to_string() != "console" || b.revision() != resized) continue;
      const double x_side = b.bounds_mm()[1] - b.bounds_mm()[0];
      const double page_x = page["checks"]["resize"]["after"][0].get<double>();
      EXPECT_NEAR(x_side, page_x, 1e-3) << "the published x side is the page's";
      const double file_x = (file_box.bounds_mm[1] - file_box.bounds_mm[0]) *
                            file_box.T_image_box.block<3, 1>(0, 0).norm();
      EXPECT_GT(std::abs(x_side - file_x), 0.2) << "the resize did not change x";
    }
  }
  // The rotation: the console's box at that revision is turned against the file's, and rigid.
  const auto rotated = page["checks"]["rotate_revision"].get<std::uint32_t>();
  ASSERT_TRUE(boxes->wait_until(
      [&] {
        for (const auto& b : boxes->samples)
          if (b.header().source().to_string() == "console" && b.revision() == rotated) return true;
        return false;
      },
      10s));
  {
    std::lock_guard<std::mutex> lock(boxes->mutex());
    for (const auto& b : boxes->samples) {
      if (b.header().source().to_string() != "console" || b.revision() != rotated) continue;
      Eigen::Matrix3d R_edit, R_file;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          R_edit(r, c) = b.T_image_box().m()[static_cast<std::size_t>(4 * r + c)];
      R_file = file_box.T_image_box.topLeftCorner<3, 3>();
      R_file.colwise().normalize();
      EXPECT_LT((R_edit.transpose() * R_edit - Eigen::Matrix3d::Identity()).norm(), 1e-6)
          << "the published box is rigid";
      const double cos_angle =
          std::clamp(((R_file.transpose() * R_edit).trace() - 1.0) / 2.0, -1.0, 1.0);
      EXPECT_GT(std::acos(cos_angle) * 180.0 / M_PI, 2.0)
          << "the rotate drag did not turn the published box";
    }
  }
  // The roi answered that revision (the page drew it; this is the DDS side of the same mesh).
  EXPECT_TRUE(meshes->wait_until(
      [&] {
        for (const auto& m : meshes->samples)
          if (m.box_revision() >= revision && !m.triangles().empty()) return true;
        return false;
      },
      10s));
  // STOP: one StopCommand on the operator channel.
  ASSERT_TRUE(stops->wait_until([&] { return !stops->samples.empty(); }, 10s))
      << "no StopCommand arrived";
  {
    std::lock_guard<std::mutex> lock(stops->mutex());
    EXPECT_EQ(stops->samples.front().channel().to_string(), "operator");
    EXPECT_EQ(stops->samples.front().rule().to_string(), "operator");
    EXPECT_EQ(stops->samples.front().header().source().to_string(), "console");
    EXPECT_EQ(stops->samples.front().kind(), lamina::STOP_MOTION);
  }
  // The screenshot artefact: a PNG with something in it.
  std::ifstream png(shot, std::ios::binary);
  ASSERT_TRUE(png) << shot;
  char sig[8] = {};
  png.read(sig, 8);
  EXPECT_EQ(std::string(sig + 1, 3), "PNG");
  EXPECT_GT(std::filesystem::file_size(shot), 20000u);
  std::cout << "screenshot: " << shot << "\n";
  bench.terminate();
  EXPECT_TRUE(bench.wait(20s).has_value());
  host.stop_all();
}

// The whole bench grinding on the simulators (run_bench, tests/support/bench; composed): while the
// arm runs, the page shows the verified plan, the registration, the live tool, the armed monitors,
// the surface and the points; its STOP button then stops the arm (the run ends "stopped").
TEST(ConsoleBrowser, DuringARunShowsPlanRobotAndMonitorsAndStopStopsTheArm) {
  const std::string dir = std::string(LAMINA_ARTEFACT_DIR) + "/console_live";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const BenchScene scene = make_bench_scene(dir);
  BenchDeployment dep;
  dep.tag = "live";
  // 0.5 mm layers (bench.yaml's own) instead of the e2e runs' 1 mm: a run long enough for
  // chromium to start and load the page on a loaded machine before the plan ends. The monitors
  // keep bench.yaml's thresholds.
  dep.sets = {"planner.layer_mm=0.5"};
  std::optional<int> driver_rc;
  std::string driver_log;
  const BenchOutcome out = run_bench(scene, dep, [&](BenchRun& run) {
    std::string url;
    for (int i = 0; i < 100 && url.empty(); ++i) {
      const std::string log = read_file(run.dir() + "/bench.log");
      const auto at = log.find("console: http://");
      if (at != std::string::npos) url = log.substr(at + 9, log.find('\n', at) - at - 9);
      if (url.empty()) std::this_thread::sleep_for(50ms);
    }
    ASSERT_FALSE(url.empty()) << "the bench did not print the console's URL";
    ChildProcess driver(
        {"/usr/bin/node",
         std::string(LAMINA_SOURCE_DIR) + "/components/console/web/tests/drive_console.mjs", "live",
         "--url", url, "--screenshot", dir + "/console-live.png", "--timeout-s", "60"},
        dir + "/driver.log");
    driver_rc = driver.wait(120s);
    driver_log = driver.log();
  });
  std::cout << "page side: " << driver_log << "\n";
  ASSERT_EQ(driver_rc, 0) << driver_log;
  EXPECT_EQ(out.state, "stopped") << "the console's STOP did not stop the run";
  EXPECT_NE(out.execute_rc, 0);
  EXPECT_LT(out.final_tcp_speed_m_s, 1e-3) << "the arm still moves after STOP";
  EXPECT_TRUE(std::filesystem::exists(dir + "/console-live.png"));
  std::cout << "screenshot: " << dir << "/console-live.png\n";
}

}  // namespace
}  // namespace lamina::testing
