// Glue: maps a loaded Volume to VolumeInfo + VolumeChunk samples. Loading and the phantom live
// in the algorithm library (no DDS); the wire format in imaging_dds.
#include "lamina/volume/volume_component.hpp"
#include "lamina/core/clock.hpp"

#include <time.h>

#include <fstream>
#include <optional>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "lamina/imaging_dds/volume_transport.hpp"
#include "lamina/volume/phantom_files.hpp"
#include "lamina/volume/volume_io.hpp"
#include "volumePubSubTypes.h"

namespace lamina::volume {

namespace {

using core::monotonic_ns;

// A deterministic pattern of the requested size: benchmarks need big volumes fast.
imaging::Volume synthetic_volume(const imaging::Volume::Dims& dims) {
  imaging::Volume v(dims, Eigen::Vector3d::Constant(0.5), Eigen::Vector3d::Zero(),
                    Eigen::Matrix3d::Identity(), std::int16_t{0});
  std::int16_t* p = v.data();
  const std::size_t n = v.voxel_count();
  for (std::size_t i = 0; i < n; ++i)
    p[i] = static_cast<std::int16_t>((i * 2654435761u >> 7) % 3000 - 1000);
  return v;
}

class VolumeComponent : public core::Component {
 public:
  explicit VolumeComponent(core::ComponentContext ctx) : Component(std::move(ctx)) {
    const auto prefix = params().get<std::string>("topic_prefix", "lamina/volume");
    info_out_ = &declare_output<lamina::VolumeInfoPubSubType>(prefix + "/info", "latched");
    chunk_out_ = &declare_output<lamina::VolumeChunkPubSubType>(prefix + "/chunks", "bulk");
  }

 protected:
  void on_configure() override {
    const auto source = params().get_choice("source", "phantom", {"phantom", "file", "synthetic"});
    const auto chunk_mib = params().get_double("chunk_mib", 2.0, 0.0625, 64.0);
    wait_for_readers_ = static_cast<int32_t>(params().get_int("wait_for_readers", 0, 0, 64));
    timing_out_ = params().get<std::string>("timing_out", "");
    imaging::VolumeDescription d;
    d.chunk_bytes = static_cast<std::uint32_t>(chunk_mib * (1 << 20)) & ~1u;
    if (source == "file") {
      const auto path = params().require<std::string>("path");
      LoadOptions options;
      options.dicom_series_uid = params().get<std::string>("series_uid", "");
      options.warning = [this](const std::string& w) { log().warn("{}", w); };
      try {
        volume_.emplace(load_volume(path, options));
      } catch (const VolumeError& e) {
        params().fail("path", std::string("cannot be loaded: ") + e.what());
      }
      d.source_uri = path;
      d.modality = "CT";
    } else if (source == "synthetic") {
      const auto dims = params().get<std::vector<std::uint32_t>>("synthetic_dims", {512, 512, 256});
      if (dims.size() != 3 || dims[0] == 0 || dims[1] == 0 || dims[2] == 0) {
        params().fail("synthetic_dims", "must be three positive integers");
      }
      volume_.emplace(synthetic_volume({dims[0], dims[1], dims[2]}));
      d.source_uri = "synthetic";
      d.modality = "synthetic";
    } else {
      PhantomOptions options;
      options.spacing_mm =
          Eigen::Vector3d::Constant(params().get_double("phantom_spacing_mm", 0.3, 0.05, 5.0));
      options.noise_sigma_hu =
          params().get_double("phantom_noise_hu", options.noise_sigma_hu, 0.0, 1000.0);
      options.seed = static_cast<std::uint64_t>(params().get_int("phantom_seed", 1, 0, 1LL << 62));
      volume_.emplace(generate_phantom(options));
      d.source_uri = "phantom";
      d.modality = "phantom";
    }
    info_ = imaging::make_volume_info(*volume_, d);
    const std::string fallback_id = d.modality + "-" + info_.checksum().to_string().substr(8, 8);
    info_.volume_id(params().get<std::string>("volume_id", fallback_id));
    log().info("volume '{}': {} x {} x {} voxels, {:.1f} MiB in {} chunks",
               info_.volume_id().to_string(), info_.dims()[0], info_.dims()[1], info_.dims()[2],
               info_.total_bytes() / 1048576.0, info_.chunk_count());
  }

  void on_start() override {
    add_timer(std::chrono::milliseconds(5), [this] {
      if (published_ || chunk_out_->matched_readers() < wait_for_readers_) return;
      published_ = true;
      publish();
    });
  }

 private:
  // One chunk per task, each posting the next: the executor's timers (the heartbeat) run
  // between chunks, so a monitor never sees this component silent while a large volume, held
  // back by the bulk profile's flow controller, is on its way.
  void publish() {
    info_out_->publish(info_);
    first_write_ns_ = monotonic_ns();
    post([this] { publish_chunk(0); });
  }

  void publish_chunk(std::uint32_t i) {
    if (i < info_.chunk_count()) {
      imaging::fill_volume_chunk(*volume_, info_, i, chunk_);
      if (!chunk_out_->publish(chunk_)) {
        fault("chunk " + std::to_string(i) + " of volume '" + info_.volume_id().to_string() +
              "' could not be written");
        return;
      }
      post([this, i] { publish_chunk(i + 1); });
      return;
    }
    const int64_t first = first_write_ns_;
    const int64_t last = monotonic_ns();
    log().info("published volume '{}' ({} chunks) in {:.1f} ms", info_.volume_id().to_string(),
               info_.chunk_count(), (last - first) / 1e6);
    if (!timing_out_.empty()) {
      std::ofstream(timing_out_) << nlohmann::json{{"first_write_ns", first},
                                                   {"last_write_ns", last},
                                                   {"bytes", info_.total_bytes()}}
                                        .dump()
                                 << "\n";
    }
  }

  core::Output<lamina::VolumeInfo>* info_out_ = nullptr;
  core::Output<lamina::VolumeChunk>* chunk_out_ = nullptr;
  std::optional<imaging::Volume> volume_;
  lamina::VolumeInfo info_;
  int32_t wait_for_readers_ = 0;
  std::string timing_out_;
  bool published_ = false;
  lamina::VolumeChunk chunk_;  // reused: a chunk is megabytes
  int64_t first_write_ns_ = 0;
};

}  // namespace

void register_components(core::ComponentRegistry& registry) {
  registry.add<VolumeComponent>(
      "volume", "loads a CT/C-arm volume (or the phantom) and serves it over DDS",
      {"chunk_mib", "path", "phantom_noise_hu", "phantom_seed", "phantom_spacing_mm", "series_uid",
       "source", "synthetic_dims", "timing_out", "topic_prefix", "volume_id", "wait_for_readers"});
}

}  // namespace lamina::volume
