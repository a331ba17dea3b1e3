// The ndi_adapter component hosted with core::Host on a pid-derived domain, against the
// in-process simulator: ToolPose samples carry the right values and flags, the pose relative
// to M_B matches the scene, and a lost link turns every tool MISSING.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <condition_variable>
#include <functional>
#include <mutex>

#include "lamina/core/host.hpp"
#include "lamina/ndi_adapter/ndi_component.hpp"
#include "ndi_sim.hpp"
#include "process.hpp"
#include "trackerPubSubTypes.h"

using namespace std::chrono_literals;
namespace sim = lamina::sim::ndi;
using lamina::core::ComponentSpec;
using lamina::core::Host;
using lamina::core::HostOptions;

namespace {

// Records samples of one topic. The writer offers a deadline of 3 tracker periods (150 ms at
// 20 Hz), so a reader must request at least that much or DDS refuses to match them.
template <class Support>
class Collector : public lamina::core::Component {
 public:
  using T = typename Support::type;
  explicit Collector(lamina::core::ComponentContext ctx) : Component(std::move(ctx)) {
    lamina::core::QosOverrides qos;
    qos.deadline = std::chrono::milliseconds(params().get_int("deadline_ms", 500, 1, 100000));
    declare_input<Support>(
        params().template require<std::string>("topic"), "telemetry",
        [this](const T& s, const lamina::core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m_);
          samples.push_back(s);
          cv_.notify_all();
        },
        qos);
  }
  bool wait_until(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(m_);
    return cv_.wait_for(lock, timeout, pred);
  }
  std::mutex& mutex() { return m_; }
  std::vector<T> samples;

 private:
  std::mutex m_;
  std::condition_variable cv_;
};
using PoseCollector = Collector<lamina::ToolPosePubSubType>;
using FrameCollector = Collector<lamina::TrackerFramePubSubType>;
Eigen::Isometry3d iso(const lamina::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(p.orientation().w(), p.orientation().x(), p.orientation().y(),
                                  p.orientation().z())
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(p.position_mm().x(), p.position_mm().y(), p.position_mm().z());
  return T;
}
}  // namespace

TEST(NdiComponent, PublishesToolPosesWithFlagsAndPosesRelativeToTheBase) {
  auto scene = sim::default_scene();
  for (auto& t : scene.tools) {
    if (t.tool_id == "M_R") t.hidden = {{0, 1e9}};  // occluded for the whole test
  }
  sim::Device device(scene);
  sim::Server server(device, {});
  server.start();

  lamina::core::ComponentRegistry registry;
  lamina::ndi::register_components(registry);
  registry.add<PoseCollector>("pose_collector", "");
  registry.add<FrameCollector>("frame_collector", "");
  const int domain = lamina::testing::test_domain("ndi_component");
  const std::string prefix = "lamina/test/tracker_" + std::to_string(domain);

  HostOptions ho;
  ho.domain_id = domain;
  ho.participant_name = "ndi_test";
  ho.heartbeats = false;
  Host host(ho);
  auto& poses = dynamic_cast<PoseCollector&>(host.add(
      registry, ComponentSpec{"poses", "pose_collector",
                              lamina::core::make_params({{"topic", prefix + "/tool_pose"}})}));
  auto& frames = dynamic_cast<FrameCollector&>(
      host.add(registry, ComponentSpec{"frames", "frame_collector",
                                       lamina::core::make_params({{"topic", prefix + "/frame"}})}));
  host.add(
      registry,
      ComponentSpec{
          "tracker", "ndi_adapter",
          lamina::core::make_params(
              {{"transport", "serial"},
               {"device", server.pty_path()},
               {"baud", 115200},
               {"mode", "bx"},
               {"rate_hz", 20.0},
               {"topic_prefix", prefix},
               {"tools",
                std::vector<YAML::Node>{
                    lamina::core::make_params({{"tool_id", "M_B"}, {"rom", "builtin:M_B"}}),
                    lamina::core::make_params({{"tool_id", "M_R"}, {"rom", "builtin:M_R"}}),
                    lamina::core::make_params({{"tool_id", "M_P"}, {"rom", "builtin:M_P"}})}}})});
  host.configure_all();
  host.start_all();

  auto count = [&](const std::string& id, lamina::ToolStatus st) {
    int n = 0;
    for (const auto& p : poses.samples) n += p.tool_id().to_string() == id && p.status() == st;
    return n;
  };
  ASSERT_TRUE(poses.wait_until(
      [&] {
        return count("M_P", lamina::TOOL_VALID) >= 10 && count("M_R", lamina::TOOL_MISSING) >= 10;
      },
      20s));
  ASSERT_TRUE(frames.wait_until([&] { return frames.samples.size() >= 5; }, 5s));
  {
    std::lock_guard<std::mutex> lock(poses.mutex());
    const auto& mb_truth = scene.tools[0];
    const auto& mp_truth = scene.tools[2];
    for (const auto& p : poses.samples) {
      const std::string id = p.tool_id().to_string();
      EXPECT_EQ(p.header().frame_id().to_string(), "tracker");
      EXPECT_GT(p.frame_number(), 0u);
      if (id == "M_R") {
        EXPECT_EQ(p.status(), lamina::TOOL_MISSING);
        EXPECT_FALSE(p.relative_valid());
        EXPECT_EQ(p.pose_camera().position_mm().z(), 0.0) << "no stale pose for a missing tool";
        continue;
      }
      ASSERT_EQ(p.status(), lamina::TOOL_VALID) << id;
      EXPECT_GT(p.rms_error_mm(), 0.0);
      EXPECT_NE(p.port_handle(), 0u);
      ASSERT_TRUE(p.relative_valid()) << id;
      const Eigen::Isometry3d T_tracker_tool = iso(p.pose_camera());
      const double t_s = p.frame_number() / 60.0;
      const Eigen::Isometry3d truth = sim::true_pose(id == "M_B" ? mb_truth : mp_truth, t_s);
      EXPECT_LT((T_tracker_tool.translation() - truth.translation()).norm(), 1.5) << id;
      if (id == "M_B") {
        EXPECT_LT(iso(p.pose_base()).translation().norm(), 1e-9)
            << "M_B relative to itself is the identity";
      } else {
        const Eigen::Isometry3d rel_truth = sim::true_pose(mb_truth, t_s).inverse() * truth;
        EXPECT_LT((iso(p.pose_base()).translation() - rel_truth.translation()).norm(), 2.0);
        const Eigen::Quaterniond qa(iso(p.pose_base()).rotation()), qb(rel_truth.rotation());
        EXPECT_LT(qa.angularDistance(qb), 0.3 * M_PI / 180);
      }
    }
  }
  {
    std::lock_guard<std::mutex> lock(frames.mutex());
    for (const auto& f : frames.samples) {
      ASSERT_EQ(f.tools().size(), 3u);
      EXPECT_EQ(f.tools()[0].tool_id().to_string(), "M_B");
      EXPECT_EQ(f.tools()[0].frame_number(), f.frame_number());
    }
  }
  // Link lost: every tool is published MISSING (no reader keeps the last pose as current).
  std::size_t before;
  {
    std::lock_guard<std::mutex> lock(poses.mutex());
    before = poses.samples.size();
  }
  server.stop();
  ASSERT_TRUE(poses.wait_until(
      [&] {
        int missing_mp = 0;
        for (std::size_t i = before; i < poses.samples.size(); ++i) {
          missing_mp += poses.samples[i].tool_id().to_string() == "M_P" &&
                        poses.samples[i].status() == lamina::TOOL_MISSING;
        }
        return missing_mp >= 1;
      },
      10s));
  host.stop_all();
  for (const auto& c : host.components())
    EXPECT_TRUE(c->fault_reason().empty()) << c->name() << ": " << c->fault_reason();
}

TEST(NdiComponent, BadParametersAreClearErrors) {
  lamina::core::ComponentRegistry registry;
  lamina::ndi::register_components(registry);
  HostOptions ho;
  ho.domain_id = lamina::testing::test_domain("ndi_params");
  ho.heartbeats = false;
  using lamina::core::make_params;
  const std::vector<YAML::Node> m_b{make_params({{"tool_id", "M_B"}})};
  for (const YAML::Node& params :
       {make_params({{"transport", "serial"}, {"tools", m_b}}),  // no device
        make_params(
            {{"transport", "serial"}, {"device", "/dev/null"}, {"baud", 12345}, {"tools", m_b}}),
        make_params({{"transport", "tcp"}, {"tools", std::vector<YAML::Node>{}}}),
        make_params({{"transport", "tcp"},
                     {"tools", std::vector<YAML::Node>{make_params(
                                   {{"tool_id", "M_B"}, {"rom", "/nonexistent.rom"}})}}}),
        make_params({{"transport", "tcp"}, {"mode", "gx"}, {"tools", m_b}})}) {
    Host host(ho);
    host.add(registry, ComponentSpec{"tracker", "ndi_adapter", params});
    EXPECT_THROW(host.configure_all(), lamina::core::ParameterError) << YAML::Dump(params);
  }
}
