// Glue of the roi component: assembles the volume, keeps the latest box, runs extract_roi on
// the component's own thread and publishes the mesh and the filtered ROI. Ports and
// parameters: lamina/roi/roi_component.hpp.
#include "lamina/roi/roi_component.hpp"

#include <optional>
#include <stdexcept>
#include <string>

#include <spdlog/spdlog.h>

#include "lamina/core/errors.hpp"
#include "imagingPubSubTypes.h"
#include "lamina/core/component.hpp"
#include "lamina/imaging_dds/volume_transport.hpp"
#include "lamina/roi/roi.hpp"
#include "lamina/imaging_dds/box_transport.hpp"
#include "sample_conversions.hpp"
#include "volumePubSubTypes.h"

namespace lamina::roi {
namespace {

struct PendingBox {
  imaging::BoundingBox box;
  std::uint32_t revision = 0;
  std::string volume_id;  // empty: whichever volume is current
};

class RoiComponent : public core::Component {
 public:
  explicit RoiComponent(core::ComponentContext ctx) : Component(std::move(ctx)) {
    const auto volume_prefix = params().get<std::string>("volume_topic_prefix", "lamina/volume");
    const auto prefix = params().get<std::string>("topic_prefix", "lamina/roi");
    const auto history = params().get_int("filtered_history_chunks", 64, 1, 4096);
    declare_input<lamina::VolumeInfoPubSubType>(
        volume_prefix + "/info", "latched",
        [this](const lamina::VolumeInfo& info, const core::SampleMeta&) {
          if (!assembler_.on_info(info)) log().error("{}", assembler_.error());
          check_volume();
        });
    declare_input<lamina::VolumeChunkPubSubType>(
        volume_prefix + "/chunks", "bulk",
        [this](const lamina::VolumeChunk& c, const core::SampleMeta&) {
          if (!assembler_.on_chunk(c)) log().error("{}", assembler_.error());
          check_volume();
        });
    declare_input<lamina::BoundingBoxPubSubType>(
        prefix + "/box", "command",
        [this](const lamina::BoundingBox& b, const core::SampleMeta&) { on_box(b); });
    mesh_out_ = &declare_output<lamina::SurfaceMeshPubSubType>(prefix + "/mesh", "latched");
    filtered_info_out_ =
        &declare_output<lamina::VolumeInfoPubSubType>(prefix + "/filtered/info", "latched");
    core::QosOverrides keep_last;
    keep_last.history_depth = static_cast<int32_t>(history);
    filtered_chunks_out_ = &declare_output<lamina::VolumeChunkPubSubType>(
        prefix + "/filtered/chunks", "bulk", keep_last);
  }

 protected:
  void on_configure() override {
    options_.window.level =
        params().get_double("window_level", options_.window.level, -32768.0, 32767.0);
    options_.window.width =
        params().get_double("window_width", options_.window.width, 1e-3, 65536.0);
    options_.isoline_gray = params().get_double("isoline", 170.0, 0.0, 255.0) / 255.0;
    const auto fill = params().get<std::string>("fill", "in_box_min");
    if (fill != "in_box_min") {
      try {
        std::size_t used = 0;
        const long value = std::stol(fill, &used);
        if (used != fill.size() || value < -32768 || value > 32767) throw std::out_of_range(fill);
        options_.fill_mode = FillMode::kValue;
        options_.fill_value = static_cast<std::int16_t>(value);
      } catch (const std::exception&) {
        params().fail("fill",
                      "must be \"in_box_min\" or an integer intensity in [-32768, 32767], got '" +
                          fill + "'");
      }
    }
    options_.median.threads = static_cast<unsigned>(params().get_int("median_threads", 0, 0, 64));
    publish_filtered_ = params().get<bool>("publish_filtered", true);
    chunk_bytes_ = static_cast<std::uint32_t>(params().get_double("chunk_mib", 2.0, 0.0625, 64.0) *
                                              (1 << 20)) &
                   ~1u;
    try {
      options_.validate();
    } catch (const core::InvalidArgument& e) {
      params().fail("isoline", e.what());
    }
  }

 private:
  void check_volume() {
    if (assembler_.state() == imaging::VolumeAssembler::State::Failed) {
      log().error("volume not received: {}", assembler_.error());
      return;
    }
    if (assembler_.state() != imaging::VolumeAssembler::State::Complete) return;
    volume_id_ = assembler_.info()->volume_id().to_string();
    volume_ = assembler_.take_volume();
    log().info("volume '{}' received ({} x {} x {})", volume_id_, volume_->dims()[0],
               volume_->dims()[1], volume_->dims()[2]);
    if (latest_) schedule();
  }

  void on_box(const lamina::BoundingBox& sample) {
    // An edit runs once: the same box id and revision again is a sender re-sending until it
    // is answered (`lamina operator box`), not a new edit.
    if (latest_ && latest_->box.box_id == sample.box_id().to_string() &&
        latest_->revision == sample.revision())
      return;
    PendingBox pending{imaging::box_from_idl(sample), sample.revision(),
                       sample.volume_id().to_string()};
    try {
      pending.box.validate();
    } catch (const core::InvalidArgument& e) {
      log().error("box revision {} rejected: {}", pending.revision, e.what());
      return;
    }
    latest_ = std::move(pending);
    schedule();
  }

  // Coalesces edits: samples already queued run before the posted task, so a burst of box
  // edits costs one computation, on the newest box.
  void schedule() {
    if (scheduled_) return;
    scheduled_ = true;
    post([this] {
      scheduled_ = false;
      process();
    });
  }

  void process() {
    if (!latest_ || !volume_) return;
    const PendingBox& b = *latest_;
    if (!b.volume_id.empty() && b.volume_id != volume_id_) {
      log().warn("box '{}' revision {} is for volume '{}', have '{}': waiting for that volume",
                 b.box.box_id, b.revision, b.volume_id, volume_id_);
      return;
    }
    std::optional<RoiResult> computed;
    try {
      computed.emplace(extract_roi(*volume_, b.box, options_));
    } catch (const std::exception& e) {
      log().error("box '{}' revision {} not processed: {}", b.box.box_id, b.revision, e.what());
      return;
    }
    const RoiResult& result = *computed;
    lamina::SurfaceMesh mesh;
    fill_mesh_sample(result.mesh, mesh);
    mesh.volume_id(volume_id_);
    mesh.box_id(b.box.box_id);
    mesh.box_revision(b.revision);
    mesh.isovalue(result.isovalue);
    mesh.compute_ms(result.timings.total_ms);
    if (!mesh_out_->publish(mesh)) {
      fault("mesh of box '" + b.box.box_id + "' revision " + std::to_string(b.revision) +
            " could not be written");
      return;
    }
    log().info(
        "box '{}' revision {}: {} triangles in {:.1f} ms (crop+fill {:.1f}, median {:.1f}, "
        "isosurface {:.1f})",
        b.box.box_id, b.revision, result.mesh.triangle_count(), result.timings.total_ms,
        result.timings.crop_fill_ms, result.timings.median_ms, result.timings.isosurface_ms);
    if (publish_filtered_) publish_filtered(result, b);
  }

  void publish_filtered(const RoiResult& result, const PendingBox& b) {
    imaging::VolumeDescription d;
    // "<box_id>@<revision>": how the sampler tells which box edit a filtered volume belongs to.
    d.volume_id = imaging::derived_volume_id(b.box.box_id, b.revision);
    d.source_uri = volume_id_;
    d.modality = "roi";
    d.chunk_bytes = chunk_bytes_;
    lamina::VolumeInfo info = imaging::make_volume_info(result.filtered, d);
    // Info first, then chunks, as the volume component does (the assembler accepts either).
    if (!filtered_info_out_->publish(info)) {
      fault("filtered ROI info could not be written");
      return;
    }
    lamina::VolumeChunk chunk;
    for (std::uint32_t i = 0; i < info.chunk_count(); ++i) {
      imaging::fill_volume_chunk(result.filtered, info, i, chunk);
      if (!filtered_chunks_out_->publish(chunk)) {
        fault("filtered ROI chunk " + std::to_string(i) + " could not be written");
        return;
      }
    }
  }

  imaging::VolumeAssembler assembler_;
  std::optional<imaging::Volume> volume_;
  std::string volume_id_;
  std::optional<PendingBox> latest_;
  bool scheduled_ = false;
  RoiOptions options_;
  bool publish_filtered_ = true;
  std::uint32_t chunk_bytes_ = imaging::kDefaultChunkBytes;
  core::Output<lamina::SurfaceMesh>* mesh_out_ = nullptr;
  core::Output<lamina::VolumeInfo>* filtered_info_out_ = nullptr;
  core::Output<lamina::VolumeChunk>* filtered_chunks_out_ = nullptr;
};

}  // namespace

void register_components(core::ComponentRegistry& registry) {
  registry.add<RoiComponent>(
      "roi", "bounding box in, bone surface (and filtered ROI) out: METHOD §2, Algorithm 1",
      {"chunk_mib", "fill", "filtered_history_chunks", "isoline", "median_threads",
       "publish_filtered", "topic_prefix", "volume_topic_prefix", "window_level", "window_width"});
}

}  // namespace lamina::roi
