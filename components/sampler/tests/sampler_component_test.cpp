// The sampler component over real Fast DDS on loopback: a filtered volume and a box in,
// SurfacePairs out, identical to calling the algorithm directly; and a box edit never gets
// surface points from the previous edit's volume.
#include <unistd.h>

#include <condition_variable>
#include <mutex>

#include <gtest/gtest.h>

#include "imagingPubSubTypes.h"
#include "lamina/core/host.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/imaging_dds/box_transport.hpp"
#include "lamina/imaging_dds/volume_transport.hpp"
#include "lamina/sampler/sampler.hpp"
#include "lamina/sampler/sampler_component.hpp"
#include "volumePubSubTypes.h"

using namespace std::chrono_literals;
using namespace lamina;

namespace {

// Publishes what the test hands it, and collects SurfacePairs.
class Bench : public core::Component {
 public:
  explicit Bench(core::ComponentContext ctx) : Component(std::move(ctx)) {
    const auto p = params().require<std::string>("prefix");
    info = &declare_output<lamina::VolumeInfoPubSubType>(p + "/filtered/info", "latched");
    chunks = &declare_output<lamina::VolumeChunkPubSubType>(p + "/filtered/chunks", "bulk");
    box = &declare_output<lamina::BoundingBoxPubSubType>(p + "/box", "command");
    declare_input<lamina::SurfacePairsPubSubType>(
        p + "/pairs", "latched", [this](const lamina::SurfacePairs& s, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m);
          received.push_back(s);
          cv.notify_all();
        });
  }
  core::Output<lamina::VolumeInfo>* info = nullptr;
  core::Output<lamina::VolumeChunk>* chunks = nullptr;
  core::Output<lamina::BoundingBox>* box = nullptr;
  std::mutex m;
  std::condition_variable cv;
  std::vector<lamina::SurfacePairs> received;
};

}  // namespace

TEST(SamplerComponent, PublishesTheAlgorithmsResultForTheMatchingBoxRevision) {
  const int domain = 1 + static_cast<int>((::getpid() * 7 + 3) % 200);
  const std::string prefix = "lamina/test/sampler_" + std::to_string(domain);
  core::ComponentRegistry registry;
  sampler::register_components(registry);
  registry.add<Bench>("bench", "");
  core::HostOptions ho;
  ho.domain_id = domain;
  ho.heartbeats = false;
  core::Host host(ho);
  host.add(registry, {"sampler", "sampler",
                      core::make_params({{"box_topic", prefix + "/box"},
                                         {"volume_prefix", prefix + "/filtered"},
                                         {"pairs_topic", prefix + "/pairs"}})});
  auto& bench = dynamic_cast<Bench&>(
      host.add(registry, {"bench", "bench", core::make_params({{"prefix", prefix}})}));
  host.configure_all();
  host.start_all();

  imaging::PhantomOptions po;
  po.noise_sigma_hu = 0;
  const imaging::PhantomModel model(po);
  const auto volume = imaging::generate_phantom(model);
  const auto box = model.default_box();
  imaging::VolumeDescription d;
  d.volume_id = imaging::derived_volume_id(box.box_id, 3);
  auto info = imaging::make_volume_info(volume, d);
  bench.info->publish(info);
  lamina::VolumeChunk chunk;
  for (std::uint32_t i = 0; i < info.chunk_count(); ++i) {
    imaging::fill_volume_chunk(volume, info, i, chunk);
    ASSERT_TRUE(bench.chunks->publish(chunk));
  }
  // Wait until the sampler's box reader has matched before sending commands to it.
  for (int i = 0; i < 500 && bench.box->matched_readers() == 0; ++i)
    std::this_thread::sleep_for(10ms);
  ASSERT_EQ(bench.box->matched_readers(), 1);

  // An older edit of the box: its volume is not this one, so nothing may come back. The edits
  // are re-sent until an answer comes: discovery is one-sided for a moment, and a command sent
  // before the sampler's reader knows this writer is not delivered (volatile, by design).
  std::unique_lock<std::mutex> lock(bench.m);
  for (int attempt = 0; attempt < 30 && bench.received.empty(); ++attempt) {
    lock.unlock();
    auto old_box = imaging::box_to_idl(box, 2);
    bench.box->publish(old_box);
    auto current = imaging::box_to_idl(box, 3);
    bench.box->publish(current);
    lock.lock();
    bench.cv.wait_for(lock, 1s, [&] { return !bench.received.empty(); });
  }
  ASSERT_FALSE(bench.received.empty()) << "no SurfacePairs arrived";
  const auto& got = bench.received.front();
  EXPECT_EQ(got.box_revision(), 3u) << "pairs from the older box edit were published";
  const auto want = sampler::sample_surfaces(volume, box);
  ASSERT_EQ(got.pairs().size(), want.cells.size());
  EXPECT_EQ(got.rows(), want.rows);
  EXPECT_EQ(got.cols(), want.cols);
  for (size_t i = 0; i < want.cells.size(); ++i) {
    const auto& p = got.pairs()[i];
    const auto& c = want.cells[i];
    EXPECT_EQ(p.upper_hit(), c.upper.hit());
    EXPECT_EQ(p.lower_hit(), c.lower.hit());
    EXPECT_DOUBLE_EQ(p.upper_mm().z(), c.upper.p_image_mm.z());
    EXPECT_DOUBLE_EQ(p.lower_mm().x(), c.lower.p_image_mm.x());
  }
  EXPECT_DOUBLE_EQ(got.up_direction().y(), want.up_direction.y());
}
