// Glue: BoundingBox + filtered ROI samples in, SurfacePairs out. The work is sample_surfaces().
#include "lamina/sampler/sampler_component.hpp"

#include <optional>

#include <spdlog/spdlog.h>

#include "imagingPubSubTypes.h"
#include "lamina/imaging_dds/box_transport.hpp"
#include "lamina/imaging_dds/geometry.hpp"
#include "lamina/imaging_dds/volume_transport.hpp"
#include "lamina/sampler/sampler.hpp"
#include "volumePubSubTypes.h"

namespace lamina::sampler {

namespace {

class SamplerComponent : public core::Component {
 public:
  explicit SamplerComponent(core::ComponentContext ctx) : Component(std::move(ctx)) {
    const auto box_topic = params().get<std::string>("box_topic", "lamina/roi/box");
    const auto volume_prefix = params().get<std::string>("volume_prefix", "lamina/roi/filtered");
    const auto pairs_topic = params().get<std::string>("pairs_topic", "lamina/sampler/pairs");
    pairs_out_ = &declare_output<lamina::SurfacePairsPubSubType>(pairs_topic, "latched");
    declare_input<lamina::BoundingBoxPubSubType>(
        box_topic, "command", [this](const lamina::BoundingBox& b, const core::SampleMeta&) {
          // An edit runs once (a sender re-sends it until the pairs answer).
          if (box_ && box_->box_id() == b.box_id() && box_->revision() == b.revision()) return;
          box_ = b;
          try_sample();
        });
    declare_input<lamina::VolumeInfoPubSubType>(
        volume_prefix + "/info", "latched",
        [this](const lamina::VolumeInfo& info, const core::SampleMeta&) {
          if (!assembler_.on_info(info)) log().error("{}", assembler_.error());
          take_volume();
        });
    declare_input<lamina::VolumeChunkPubSubType>(
        volume_prefix + "/chunks", "bulk",
        [this](const lamina::VolumeChunk& c, const core::SampleMeta&) {
          if (!assembler_.on_chunk(c)) log().error("{}", assembler_.error());
          take_volume();
        });
  }

 protected:
  void on_configure() override {
    options_.max_points =
        static_cast<std::uint32_t>(params().get_int("max_points", 48, 4, 1000000));
    options_.window.level =
        params().get_double("window_level", options_.window.level, -5000, 10000);
    options_.window.width = params().get_double("window_width", options_.window.width, 1e-3, 20000);
    options_.isoline_gray =
        params().get_double("isoline_gray", options_.isoline_gray, 1e-6, 1.0 - 1e-6);
  }

 private:
  void take_volume() {
    if (assembler_.state() != imaging::VolumeAssembler::State::Complete) return;
    volume_id_ = assembler_.info()->volume_id().to_string();
    volume_ = assembler_.take_volume();
    try_sample();
  }

  void try_sample() {
    if (!box_ || !volume_) return;
    const long long wanted = imaging::revision_of_derived_volume(volume_id_);
    if (wanted >= 0 &&
        volume_id_ != imaging::derived_volume_id(box_->box_id().to_string(), box_->revision())) {
      return;  // the filtered volume of this box edit has not arrived yet
    }
    const auto box = imaging::box_from_idl(*box_);
    SurfaceSamples s;
    try {
      s = sample_surfaces(*volume_, box, options_);
    } catch (const std::exception& e) {
      log().error("box '{}' revision {}: {}", box.box_id, box_->revision(), e.what());
      return;
    }
    lamina::SurfacePairs out;
    out.header().frame_id("I");
    out.volume_id(volume_id_);
    out.box_id(box.box_id);
    out.box_revision(box_->revision());
    out.rows(s.rows);
    out.cols(s.cols);
    out.up_direction(imaging::vector_to_idl(s.up_direction));
    out.pairs().reserve(s.cells.size());
    for (const auto& c : s.cells) {
      lamina::SurfacePair p;
      p.row(c.row);
      p.col(c.col);
      p.upper_hit(c.upper.hit());
      p.lower_hit(c.lower.hit());
      p.upper_mm(imaging::vector_to_idl(c.upper.p_image_mm));
      p.lower_mm(imaging::vector_to_idl(c.lower.p_image_mm));
      out.pairs().push_back(p);
    }
    pairs_out_->publish(out);
    log().info("box '{}' r{}: {} lights, {} upper and {} lower hits in {:.2f} ms", box.box_id,
               box_->revision(), s.cells.size(), s.hits_upper(), s.hits_lower(), s.compute_ms);
  }

  SamplerOptions options_;
  core::Output<lamina::SurfacePairs>* pairs_out_ = nullptr;
  imaging::VolumeAssembler assembler_;
  std::optional<imaging::Volume> volume_;
  std::string volume_id_;
  std::optional<lamina::BoundingBox> box_;
};

}  // namespace

void register_components(core::ComponentRegistry& registry) {
  registry.add<SamplerComponent>(
      "sampler", "light grid and ray casting to the lamina's upper and lower surfaces",
      {"box_topic", "isoline_gray", "max_points", "pairs_topic", "volume_prefix", "window_level",
       "window_width"});
}

}  // namespace lamina::sampler
