// `lamina bench console`: from a box edit to the new surface, two ways in one run.
//   baseline  a DDS writer publishes the box and waits for the roi's SurfaceMesh of that revision
//             (no browser: the middleware and Algorithm 1 alone)
//   browser   headless chromium (web/tests/drive_console.mjs) drags the box's handle with the
//             mouse; the page measures from the edit it sends to the frame in which the new
//             surface is drawn (requestAnimationFrame after the mesh upload)
// One process hosts volume (the embedded phantom), roi and console on loopback DDS; prints both
// distributions and their ratio.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "lamina/core/errors.hpp"
#include "lamina/bench/console.hpp"
#include "bench.hpp"
#include "imagingPubSubTypes.h"
#include "lamina/console/console_component.hpp"
#include "lamina/core/child_process.hpp"
#include "lamina/core/percentile.hpp"
#include "lamina/core/clock.hpp"
#include "lamina/core/host.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/imaging_dds/box_transport.hpp"
#include "lamina/roi/roi_component.hpp"
#include "lamina/volume/volume_component.hpp"

namespace lamina::bench {
namespace {

using namespace std::chrono_literals;

// Publishes boxes and waits for the mesh of each revision.
class BaselineProbe : public core::Component {
 public:
  explicit BaselineProbe(core::ComponentContext ctx) : Component(std::move(ctx)) {
    box_out = &declare_output<lamina::BoundingBoxPubSubType>("lamina/roi/box", "command");
    declare_input<lamina::SurfaceMeshPubSubType>(
        "lamina/roi/mesh", "latched",
        [this](const lamina::SurfaceMesh& m, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(mutex);
          last_revision = m.box_revision();
          last_triangles = m.triangles().size() / 3;
          last_compute_ms = m.compute_ms();
          cv.notify_all();
        });
  }
  core::Output<lamina::BoundingBox>* box_out = nullptr;
  std::mutex mutex;
  std::condition_variable cv;
  std::uint32_t last_revision = 0;
  std::size_t last_triangles = 0;
  double last_compute_ms = 0;
};

int bench_console(const ConsoleBenchOptions& o, std::ostream& out, std::ostream& err) {
  const std::string script =
      std::string(LAMINA_SOURCE_DIR) + "/components/console/web/tests/drive_console.mjs";
  for (const auto& [what, path] : {std::pair<std::string, std::string>{"node", o.node},
                                   {"chromium", o.chromium},
                                   {"driver", script}}) {
    if (!std::filesystem::exists(path))
      throw core::Error(std::string(what) + " not found at " + path +
                        " (scripts/setup installs it)");
  }
  const int domain = o.domain >= 0 ? o.domain : 100 + static_cast<int>(getpid() % 100);
  const auto dir =
      std::filesystem::temp_directory_path() / ("lamina_bench_console_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);

  imaging::PhantomOptions po;
  po.spacing_mm = Eigen::Vector3d::Constant(o.phantom_spacing_mm);
  const imaging::BoundingBox box = imaging::PhantomModel(po).default_box();
  const std::string box_path = (dir / "box.json").string();
  imaging::save_box_json(box, box_path);

  core::ComponentRegistry registry;
  volume::register_components(registry);
  roi::register_components(registry);
  console::register_components(registry);
  registry.add<BaselineProbe>("baseline_probe", "");
  core::HostOptions ho;
  ho.domain_id = domain;
  ho.participant_name = "bench_console";
  ho.heartbeats = false;
  core::Host host(ho);
  host.add(registry,
           core::ComponentSpec{"volume", "volume",
                               core::make_params({{"source", "phantom"},
                                                  {"phantom_spacing_mm", o.phantom_spacing_mm}})});
  host.add(registry,
           core::ComponentSpec{"roi", "roi", core::make_params({{"publish_filtered", false}})});
  const std::string url_file = (dir / "url").string();
  host.add(registry,
           core::ComponentSpec{
               "console", "console",
               core::make_params({{"port", 0}, {"box_file", box_path}, {"url_file", url_file}})});
  auto& probe = dynamic_cast<BaselineProbe&>(host.add(
      registry, core::ComponentSpec{"probe", "baseline_probe", YAML::Node(YAML::NodeType::Map)}));
  host.configure_all();
  host.start_all();
  std::string url;
  std::ifstream(url_file) >> url;  // written before start_all() returns
  if (url.empty()) {
    err << "error: the console did not write its URL to " << url_file << "\n";
    return 1;
  }

  print(
      out,
      "lamina bench console: %d edits each way, phantom %.2f mm voxels, box '%s', %u CPUs, domain "
      "%d\n",
      o.edits, o.phantom_spacing_mm, box.box_id.c_str(), std::thread::hardware_concurrency(),
      domain);
  print(out, "  baseline: BoundingBox -DDS-> roi (Algorithm 1) -DDS-> SurfaceMesh, no browser\n");
  print(out,
        "  browser:  mouse drag in chromium -> WebSocket -> console -DDS-> roi -DDS-> console -> "
        "WebSocket -> drawn\n");
  std::fflush(stdout);

  // Baseline: wait for the roi to be matched and the volume to be there (the first mesh).
  const auto deadline = std::chrono::steady_clock::now() + 120s;
  while (probe.box_out->matched_readers() < 2 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(20ms);
  std::vector<double> baseline;
  std::size_t triangles = 0;
  double compute_ms = 0;
  for (int i = 0; i <= o.edits; ++i) {
    imaging::BoundingBox b = box;
    b.T_image_box(0, 3) += (i % 2 == 0) ? 0.0 : 1.0;  // the browser's drags move the box too
    auto sample = imaging::box_to_idl(b, static_cast<std::uint32_t>(i + 1));
    const auto t0 = std::chrono::steady_clock::now();
    probe.box_out->publish(sample);
    std::unique_lock<std::mutex> lock(probe.mutex);
    if (!probe.cv.wait_until(lock, i == 0 ? deadline : std::chrono::steady_clock::now() + 30s, [&] {
          return probe.last_revision == static_cast<std::uint32_t>(i + 1);
        })) {
      err << "error: no surface for baseline revision " << i + 1 << "\n";
      return 1;
    }
    if (i > 0)
      baseline.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    triangles = probe.last_triangles;
    compute_ms = probe.last_compute_ms;
  }
  print(
      out,
      "  baseline: p50 %.1f ms  p99 %.1f ms  (min %.1f, max %.1f; %zu triangles, roi compute %.1f "
      "ms last)\n",
      core::percentile(baseline, 0.5), core::percentile(baseline, 0.99),
      core::percentile(baseline, 0.0), core::percentile(baseline, 1.0), triangles, compute_ms);
  std::fflush(stdout);

  const std::string log = (dir / "drive.log").string();
  std::vector<std::string> argv = {
      o.node,       script,    "bench", "--url", url, "--edits", std::to_string(o.edits),
      "--chromium", o.chromium};
  if (o.no_antialias) argv.insert(argv.end(), {"--antialias", "0"});
  core::ChildProcess driver(argv, log);
  const auto rc = driver.wait(std::chrono::minutes(10));
  host.stop_all();
  nlohmann::json r;
  std::istringstream lines(driver.log());
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty() && line[0] == '{') {
      try {
        r = nlohmann::json::parse(line);
      } catch (const nlohmann::json::exception&) {}
    }
  }
  if (!rc || *rc != 0 || !r.value("ok", false)) {
    err << "error: the browser run failed: " << r.value("error", std::string("see ") + log) << "\n"
        << driver.log() << "\n";
    return 1;
  }
  const double p50 = r["latency_ms"]["p50"].get<double>(),
               p99 = r["latency_ms"]["p99"].get<double>();
  print(
      out,
      "  browser:  p50 %.1f ms  p99 %.1f ms  (min %.1f, max %.1f; antialias %s, renderer.render() "
      "p50 %.1f ms)\n",
      p50, p99, r["latency_ms"]["min"].get<double>(), r["latency_ms"]["max"].get<double>(),
      o.no_antialias ? "off" : "on", r.value("render_call_p50_ms", std::nan("")));
  if (r.contains("parts_p50_ms")) {
    const auto& pp = r["parts_p50_ms"];
    print(out,
          "            p50 parts: edit -> console ack %.1f ms, edit -> mesh in the page %.1f ms, "
          "mesh -> drawn %.1f ms\n",
          pp.value("to_ack", std::nan("")), pp.value("to_mesh", std::nan("")),
          pp.value("mesh_to_drawn", std::nan("")));
  }
  print(out, "  ratio browser / baseline: p50 %.2f  p99 %.2f\n",
        p50 / core::percentile(baseline, 0.5), p99 / core::percentile(baseline, 0.99));
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  return 0;
}

}  // namespace

int run_bench_console(const ConsoleBenchOptions& o, std::ostream& out, std::ostream& err) {
  return bench_console(o, out, err);
}

}  // namespace lamina::bench
