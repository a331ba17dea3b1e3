// The roi component over real Fast DDS on loopback, in its own participant: a box that arrives
// before the volume is processed when the volume completes; a bad box is published nowhere; a
// new revision recomputes; the mesh and the filtered ROI equal what the algorithm gives
// directly. Isolated by a pid-derived domain and per-test topic prefixes.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#include "imagingPubSubTypes.h"
#include "lamina/core/host.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/imaging_dds/volume_transport.hpp"
#include "lamina/roi/roi.hpp"
#include "lamina/roi/roi_component.hpp"
#include "process.hpp"
#include "volumePubSubTypes.h"

using namespace std::chrono_literals;

namespace {

// The test's side of the wire: writes volumes and boxes, collects meshes and filtered ROIs.
class Operator : public lamina::core::Component {
 public:
  explicit Operator(lamina::core::ComponentContext ctx) : Component(std::move(ctx)) {
    const auto prefix = params().require<std::string>("prefix");
    info_ = &declare_output<lamina::VolumeInfoPubSubType>(prefix + "/volume/info", "latched");
    chunks_ = &declare_output<lamina::VolumeChunkPubSubType>(prefix + "/volume/chunks", "bulk");
    box_ = &declare_output<lamina::BoundingBoxPubSubType>(prefix + "/roi/box", "command");
    declare_input<lamina::SurfaceMeshPubSubType>(
        prefix + "/roi/mesh", "latched",
        [this](const lamina::SurfaceMesh& m, const lamina::core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m_);
          meshes.push_back(m);
          cv_.notify_all();
        });
    declare_input<lamina::VolumeInfoPubSubType>(
        prefix + "/roi/filtered/info", "latched",
        [this](const lamina::VolumeInfo& i, const lamina::core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m_);
          filtered.on_info(i);
          cv_.notify_all();
        });
    declare_input<lamina::VolumeChunkPubSubType>(
        prefix + "/roi/filtered/chunks", "bulk",
        [this](const lamina::VolumeChunk& c, const lamina::core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m_);
          filtered.on_chunk(c);
          cv_.notify_all();
        });
  }

  void send_volume(const lamina::imaging::Volume& v, const std::string& id) {
    lamina::imaging::VolumeDescription d;
    d.volume_id = id;
    d.modality = "phantom";
    d.chunk_bytes = 256 * 1024;  // several chunks, in any order the transport likes
    auto info = lamina::imaging::make_volume_info(v, d);
    ASSERT_TRUE(info_->publish(info));
    lamina::VolumeChunk chunk;
    for (std::uint32_t i = 0; i < info.chunk_count(); ++i) {
      lamina::imaging::fill_volume_chunk(v, info, i, chunk);
      ASSERT_TRUE(chunks_->publish(chunk));
    }
  }
  bool send_box(lamina::BoundingBox b) { return box_->publish(b); }
  int32_t box_readers() const { return box_->matched_readers(); }

  bool wait_until(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(m_);
    return cv_.wait_for(lock, timeout, pred);
  }
  std::mutex& mutex() { return m_; }

  std::vector<lamina::SurfaceMesh> meshes;
  lamina::imaging::VolumeAssembler filtered;

 private:
  lamina::core::Output<lamina::VolumeInfo>* info_ = nullptr;
  lamina::core::Output<lamina::VolumeChunk>* chunks_ = nullptr;
  lamina::core::Output<lamina::BoundingBox>* box_ = nullptr;
  std::mutex m_;
  std::condition_variable cv_;
};

lamina::core::HostOptions host_options(int domain, const std::string& name) {
  lamina::core::HostOptions o;
  o.domain_id = domain;
  o.participant_name = name;
  o.heartbeats = false;
  return o;
}

lamina::BoundingBox box_sample(const lamina::imaging::BoundingBox& b, std::uint32_t revision) {
  lamina::BoundingBox s;
  s.box_id(b.box_id);
  s.revision(revision);
  for (int i = 0; i < 6; ++i) s.bounds_mm()[i] = b.bounds_mm[i];
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) s.T_image_box().m()[4 * r + c] = b.T_image_box(r, c);  // row-major
  return s;
}

lamina::imaging::PhantomOptions phantom_options() {
  lamina::imaging::PhantomOptions o;
  o.spacing_mm = Eigen::Vector3d::Constant(0.4);
  o.fov_mm = Eigen::Vector3d(36, 36, 36);
  o.noise_sigma_hu = 10;
  return o;
}

}  // namespace

TEST(RoiComponent, BoxBeforeVolumeThenBadBoxThenNewRevision) {
  const int domain = lamina::testing::test_domain("roi-component");
  const std::string prefix = "lamina/test/roi_" + std::to_string(domain);
  lamina::core::ComponentRegistry registry;
  lamina::roi::register_components(registry);
  registry.add<Operator>("operator", "test side");

  lamina::core::Host roi_host(host_options(domain, "roi"));
  roi_host.add(registry, {"roi", "roi",
                          lamina::core::make_params({{"topic_prefix", prefix + "/roi"},
                                                     {"volume_topic_prefix", prefix + "/volume"},
                                                     {"chunk_mib", 0.25}})});
  lamina::core::Host op_host(host_options(domain, "operator"));
  auto& op = dynamic_cast<Operator&>(
      op_host.add(registry, {"op", "operator", lamina::core::make_params({{"prefix", prefix}})}));
  roi_host.configure_all();
  op_host.configure_all();
  roi_host.start_all();
  op_host.start_all();

  const lamina::imaging::PhantomModel model(phantom_options());
  const auto volume = lamina::imaging::generate_phantom(model);
  const auto box = model.default_box();
  const auto expected = lamina::roi::extract_roi(volume, box);

  // 1. The box first: the component has no volume yet and must keep it.
  const auto until = std::chrono::steady_clock::now() + 10s;
  while (op.box_readers() < 1 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(5ms);
  ASSERT_GE(op.box_readers(), 1) << "the roi component's box reader never matched";
  ASSERT_TRUE(op.send_box(box_sample(box, 1)));
  std::this_thread::sleep_for(200ms);  // proving nothing comes out yet needs a bounded wait
  {
    std::lock_guard<std::mutex> lock(op.mutex());
    EXPECT_TRUE(op.meshes.empty()) << "a mesh without a volume";
  }
  op.send_volume(volume, "phantom-test");
  ASSERT_TRUE(op.wait_until([&] { return !op.meshes.empty(); }, 30s))
      << "no mesh after the volume arrived";
  {
    std::lock_guard<std::mutex> lock(op.mutex());
    const auto& m = op.meshes.front();
    EXPECT_EQ(m.box_revision(), 1u);
    EXPECT_EQ(m.box_id().to_string(), "lamina");
    EXPECT_EQ(m.volume_id().to_string(), "phantom-test");
    EXPECT_EQ(m.header().frame_id().to_string(), "I");
    EXPECT_DOUBLE_EQ(m.isovalue(), 840.0);
    EXPECT_EQ(m.triangles(), expected.mesh.triangles);
    EXPECT_EQ(m.vertices_mm(), expected.mesh.vertices_mm);
    EXPECT_GT(m.compute_ms(), 0.0);
  }
  // The filtered ROI arrives complete, checksum-verified, with the crop's geometry.
  ASSERT_TRUE(op.wait_until(
      [&] { return op.filtered.state() == lamina::imaging::VolumeAssembler::State::Complete; },
      30s))
      << "filtered ROI incomplete: " << op.filtered.error();
  {
    std::lock_guard<std::mutex> lock(op.mutex());
    EXPECT_EQ(op.filtered.info()->volume_id().to_string(), "lamina@1");
    const auto f = op.filtered.take_volume();
    ASSERT_TRUE(f.has_value());
    EXPECT_EQ(f->checksum(), expected.filtered.checksum());
    EXPECT_TRUE(f->origin_mm().isApprox(expected.filtered.origin_mm(), 1e-12));
  }

  // 2. A bad box (NaN bound) and a box outside the volume: logged, published nowhere.
  auto bad = box;
  bad.bounds_mm[2] = std::nan("");
  ASSERT_TRUE(op.send_box(box_sample(bad, 2)));
  auto far = box;
  far.T_image_box(1, 3) += 1000.0;
  ASSERT_TRUE(op.send_box(box_sample(far, 3)));
  std::this_thread::sleep_for(
      300ms);  // again a bounded wait for an absence (both are processed by then)
  {
    std::lock_guard<std::mutex> lock(op.mutex());
    EXPECT_EQ(op.meshes.size(), 1u) << "a bad box or a box outside the volume produced a mesh";
  }
  // 3. A new revision recomputes (a smaller box gives fewer triangles).
  auto smaller = box;
  smaller.bounds_mm[1] -= 2.0;
  ASSERT_TRUE(op.send_box(box_sample(smaller, 4)));
  ASSERT_TRUE(op.wait_until([&] { return op.meshes.size() >= 2; }, 30s))
      << "no mesh for revision 4";
  std::this_thread::sleep_for(200ms);
  std::lock_guard<std::mutex> lock(op.mutex());
  ASSERT_EQ(op.meshes.size(), 2u) << "the bad boxes produced output";
  EXPECT_EQ(op.meshes[1].box_revision(), 4u);
  EXPECT_EQ(op.meshes[1].triangles().size(),
            lamina::roi::extract_roi(volume, smaller).mesh.triangles.size());
  EXPECT_LT(op.meshes[1].triangles().size(), op.meshes[0].triangles().size());
  EXPECT_NE(roi_host.components().front()->state(), lamina::core::Lifecycle::Fault);
}

TEST(RoiComponent, MeshOfAFortyMillimetreRoiArrivesWhole) {
  // The benchmark's ROI size: ~2.4 M voxels and ~10^5 triangles, a sample of a few MB on the
  // latched (synchronous, fragmented) mesh writer and several filtered-ROI chunks.
  const int domain = lamina::testing::test_domain("roi-large");
  const std::string prefix = "lamina/test/roi_large_" + std::to_string(domain);
  lamina::core::ComponentRegistry registry;
  lamina::roi::register_components(registry);
  registry.add<Operator>("operator", "test side");
  lamina::core::Host roi_host(host_options(domain, "roi"));
  roi_host.add(registry, {"roi", "roi",
                          lamina::core::make_params({{"topic_prefix", prefix + "/roi"},
                                                     {"volume_topic_prefix", prefix + "/volume"},
                                                     {"fill", -1000}})});
  lamina::core::Host op_host(host_options(domain, "operator"));
  auto& op = dynamic_cast<Operator&>(
      op_host.add(registry, {"op", "operator", lamina::core::make_params({{"prefix", prefix}})}));
  roi_host.configure_all();
  op_host.configure_all();
  roi_host.start_all();
  op_host.start_all();

  lamina::imaging::PhantomOptions o;
  o.fov_mm = Eigen::Vector3d(44, 44, 44);
  const lamina::imaging::PhantomModel model(o);
  const auto volume = lamina::imaging::generate_phantom(model);
  auto box = model.default_box();
  box.box_id = "cube40";
  box.bounds_mm = {-20, 20, -20, 20, -20, 17};
  lamina::roi::RoiOptions ro;
  ro.fill_mode = lamina::roi::FillMode::kValue;
  ro.fill_value = -1000;
  const auto expected = lamina::roi::extract_roi(volume, box, ro);
  ASSERT_GT(expected.mesh.triangle_count(), 50000u);

  op.send_volume(volume, "phantom-large");
  const auto until = std::chrono::steady_clock::now() + 10s;
  while (op.box_readers() < 1 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(5ms);
  ASSERT_TRUE(op.send_box(box_sample(box, 7)));
  ASSERT_TRUE(op.wait_until([&] { return !op.meshes.empty(); }, 60s)) << "no mesh";
  ASSERT_TRUE(op.wait_until(
      [&] { return op.filtered.state() == lamina::imaging::VolumeAssembler::State::Complete; },
      60s))
      << "filtered ROI incomplete: " << op.filtered.error();
  std::lock_guard<std::mutex> lock(op.mutex());
  EXPECT_EQ(op.meshes.front().triangles(), expected.mesh.triangles);
  EXPECT_EQ(op.meshes.front().vertices_mm(), expected.mesh.vertices_mm);
  EXPECT_EQ(op.filtered.take_volume()->checksum(), expected.filtered.checksum());
}
