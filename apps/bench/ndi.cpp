// `lamina bench ndi`: latency from the last byte of a BX reply (written by the simulator in
// this process, CLOCK_MONOTONIC) to the ToolPose sample of that frame delivered to a
// subscriber component in this process, while the ndi_adapter runs in another process
// (`lamina run`) reading the simulator over a pseudo-terminal (or TCP). Prints p50/p99.
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <thread>

#include "lamina/bench/ndi.hpp"
#include "bench.hpp"
#include "lamina/core/child_process.hpp"
#include "lamina/core/percentile.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/core/host.hpp"
#include "ndi_sim.hpp"
#include "trackerPubSubTypes.h"

namespace lamina::bench {

namespace {

int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

struct Deliveries {
  std::mutex m;
  std::map<uint32_t, int64_t> first_delivery_ns;  // frame number -> first ToolPose delivery
};

class ToolPoseProbe : public core::Component {
 public:
  ToolPoseProbe(core::ComponentContext ctx, Deliveries& d) : Component(std::move(ctx)), d_(d) {
    core::QosOverrides qos;  // at least the writer's deadline (3 tracker periods), or no match
    qos.deadline = std::chrono::seconds(1);
    declare_input<lamina::ToolPosePubSubType>(
        params().require<std::string>("topic"), "telemetry",
        [this](const lamina::ToolPose& p, const core::SampleMeta&) {
          const int64_t now = mono_ns();
          if (p.status() != lamina::TOOL_VALID) return;
          std::lock_guard<std::mutex> lock(d_.m);
          d_.first_delivery_ns.emplace(p.frame_number(), now);
        },
        qos);
  }

 private:
  Deliveries& d_;
};

}  // namespace

int run_bench_ndi(const NdiBenchOptions& o, std::ostream& out, std::ostream& err) {
  const std::string self = core::self_executable();
  const int domain = o.domain >= 0 ? o.domain : 100 + static_cast<int>(getpid() % 100);
  const std::string dir = "/tmp/lamina_bench_ndi_" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  const std::string prefix = "lamina/bench_ndi_" + std::to_string(getpid());

  auto scene = sim::ndi::default_scene();
  scene.rate_hz = o.rate_hz;
  scene.model = o.rate_hz > 20 ? "spectra" : "vicra";
  scene.frame_increment = static_cast<uint32_t>(std::max(1.0, 60.0 / o.rate_hz));
  for (auto& t : scene.tools) t.hidden.clear();
  sim::ndi::Device device(scene);
  sim::ndi::ServerOptions so;
  so.tcp = o.tcp;
  so.port = 0;
  std::mutex sent_m;
  std::map<uint32_t, int64_t> first_sent_ns;
  sim::ndi::Server server(device, so);
  server.on_tracking_reply = [&](uint32_t frame, int64_t t) {
    std::lock_guard<std::mutex> lock(sent_m);
    first_sent_ns.emplace(frame, t);
  };
  server.start();

  // The adapter runs in its own `lamina run` process, from a composition file written here.
  const std::string comp = dir + "/adapter.yaml";
  {
    YAML::Node params =
        o.tcp ? core::make_params(
                    {{"transport", "tcp"}, {"host", "127.0.0.1"}, {"port", server.port()}})
              : core::make_params(
                    {{"transport", "serial"}, {"device", server.pty_path()}, {"baud", 921600}});
    params["mode"] = o.mode;
    params["rate_hz"] = o.rate_hz;
    params["topic_prefix"] = prefix;
    for (const char* tool : {"M_B", "M_R", "M_P"}) {
      params["tools"].push_back(
          core::make_params({{"tool_id", tool}, {"rom", std::string("builtin:") + tool}}));
    }
    YAML::Node tracker = core::make_params({{"name", "tracker"}, {"type", "ndi_adapter"}});
    tracker["params"] = params;
    YAML::Node composition = core::make_params({{"domain", domain}});
    composition["components"].push_back(tracker);
    std::ofstream(comp) << YAML::Dump(composition) << "\n";
  }

  Deliveries deliveries;
  core::ComponentRegistry registry;
  registry.add("tool_pose_probe", "", [&deliveries](core::ComponentContext ctx) {
    return std::make_unique<ToolPoseProbe>(std::move(ctx), deliveries);
  });
  core::HostOptions ho;
  ho.domain_id = domain;
  ho.participant_name = "bench_ndi_subscriber";
  ho.heartbeats = false;
  core::Host host(ho);
  host.add(registry, core::ComponentSpec{"probe", "tool_pose_probe",
                                         core::make_params({{"topic", prefix + "/tool_pose"}})});
  host.configure_all();
  host.start_all();

  core::ChildProcess adapter({self, "run", comp, "--domain", std::to_string(domain), "--duration",
                              std::to_string(o.duration_s + 5)},
                             dir + "/adapter.log");
  // Warm-up: discovery and the adapter's start-up sequence, then measure.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(deliveries.m);
      if (deliveries.first_delivery_ns.size() > 10) break;
    }
    if (std::chrono::steady_clock::now() > until) {
      err << "bench ndi: no ToolPose arrived within 20 s; adapter log:\n" << adapter.log();
      host.stop_all();
      server.stop();
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  uint32_t first_measured = 0;
  {
    std::lock_guard<std::mutex> lock(deliveries.m);
    first_measured = deliveries.first_delivery_ns.rbegin()->first + 1;
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(o.duration_s));
  adapter.terminate();
  adapter.wait(std::chrono::milliseconds(5000));
  host.stop_all();
  server.stop();

  std::vector<double> latency_us;
  std::size_t frames_sent = 0;
  {
    std::lock_guard<std::mutex> a(sent_m);
    std::lock_guard<std::mutex> b(deliveries.m);
    for (const auto& [frame, sent] : first_sent_ns) {
      if (frame < first_measured) continue;
      ++frames_sent;
      const auto it = deliveries.first_delivery_ns.find(frame);
      if (it != deliveries.first_delivery_ns.end()) latency_us.push_back((it->second - sent) / 1e3);
    }
  }
  if (latency_us.size() < 10) {
    err << "bench ndi: only " << latency_us.size() << " frames measured; adapter log:\n"
        << adapter.log();
    return 1;
  }
  out << "bench ndi: BX reply last byte (simulator, " << (o.tcp ? "TCP" : "pty at 921600 baud")
      << ") -> ToolPose delivered"
      << " to a subscriber in another process than the adapter\n"
      << "  mode " << o.mode << ", " << o.rate_hz << " Hz, 3 tools, " << o.duration_s
      << " s: " << latency_us.size() << " of " << frames_sent << " frames matched\n";
  print(out, "  latency us: p50 %.1f  p90 %.1f  p99 %.1f  max %.1f  min %.1f\n",
        core::percentile(latency_us, 0.5), core::percentile(latency_us, 0.9),
        core::percentile(latency_us, 0.99), core::percentile(latency_us, 1.0),
        core::percentile(latency_us, 0.0));
  std::filesystem::remove_all(dir);
  return 0;
}

}  // namespace lamina::bench
